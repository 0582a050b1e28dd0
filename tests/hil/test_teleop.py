"""The teleop window under a real X server (Xvfb): keys in, actions and a recorded Minari episode out.

The X-server tests skip where the ``Xvfb`` binary is missing (``apt-get install xvfb xdotool``);
CI installs it, so they run there. The ``display`` fixture is in ``tests/conftest.py``.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path
from types import SimpleNamespace

import gymnasium as gym
import numpy as np
import pytest

import share_rl_envs  # noqa: F401
from tests.conftest import window_process_env
from share_rl_envs.hil import teleop
from share_rl_envs.hil.datasets import load_transitions, write_dataset
from share_rl_envs.hil.devices import KeyboardOperator, SpaceMouseOperator
from share_rl_envs.hil.generate import dataset_id_for
from share_rl_envs.hil.intervention import InterventionWrapper

ENV_ID = "ShareRL/HanDD-AMP-v1"  # learns x, y, c: the key "w" (+x) moves a learned axis
REPO = Path(__file__).resolve().parents[2]


class ScriptedKeys:
    """Wraps a real window; posts pygame key events into its queue at given frames (per episode)."""

    def __init__(self, window, script: dict[tuple[int, int], list[tuple[str, str]]]) -> None:
        self.window, self.script, self.frames, self.episode, self.shown = window, script, 0, 0, []

    def show(self, image, text=""):
        import pygame

        self.window.show(image, text)
        self.shown.append(list(np.asarray(image).shape))
        for kind, key in self.script.get((self.episode, self.frames), []):
            event = pygame.KEYDOWN if kind == "down" else pygame.KEYUP
            pygame.event.post(pygame.event.Event(event, key=pygame.key.key_code(key)))
        self.frames += 1

    def events(self):
        return self.window.events()

    def tick(self):
        self.window.tick()


class FakeSpaceMouse:
    """Stands in for pyspacemouse: the puck pushed along +y with the button held for steps 2-4."""

    def __init__(self, found: bool = True) -> None:
        self.found, self.reads = found, 0

    def open(self) -> bool:
        return self.found

    def read(self):
        held = 2 <= self.reads < 5
        self.reads += 1
        return SimpleNamespace(x=0.0, y=0.8 if held else 0.0, z=0.0, roll=0.0, pitch=0.0, yaw=0.0,
                               buttons=[int(held), 0])


def _session(device: str, out: str) -> None:
    """One window session in this (fresh) process, as a test drives it; writes a dataset and ``session.json``.

    Run in a child process started with ``DISPLAY`` set, so MuJoCo picks its display backend
    (this test process imported share_rl_envs headless, with EGL).
    """
    operator = KeyboardOperator() if device == "keyboard" else None
    if operator is None:
        sys.modules["pyspacemouse"] = FakeSpaceMouse()
        operator = SpaceMouseOperator()
    env = InterventionWrapper(gym.make(ENV_ID, max_episode_steps=12 if device == "keyboard" else 8), operator)
    window = teleop.TeleopWindow(fps=0)
    # episode 0: "w" held over steps 3-6; episode 1: "n" at frame 2 ends it unkept; episode 2: Esc quits
    keys = ScriptedKeys(window, {(0, 3): [("down", "w")], (0, 7): [("up", "w")], (1, 2): [("down", "n")],
                                 (2, 1): [("down", "escape")]})
    reset = env.reset

    def reset_and_count(**kwargs):
        if keys.frames:
            keys.episode, keys.frames = keys.episode + 1, 0
        return reset(**kwargs)

    env.reset = reset_and_count
    try:
        episodes = teleop.teleoperate(env, operator, keys, episodes=5 if device == "keyboard" else 1,
                                      log=lambda line: None)
    finally:
        window.close()
    write_dataset(episodes, "sharerl/test/teleop-v0", out, ENV_ID)
    Path(out, "session.json").write_text(json.dumps({"episodes": len(episodes), "last_episode": keys.episode,
                                                     "shown": keys.shown[0]}))


def _run_session(device: str, display: str, out: Path) -> tuple[dict, object]:
    code = f"from tests.hil.test_teleop import _session; _session({device!r}, {str(out)!r})"
    done = subprocess.run([sys.executable, "-c", code], cwd=REPO, env=window_process_env(display),
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    return (json.loads((out / "session.json").read_text()),
            load_transitions("sharerl/test/teleop-v0", out, gym.make(ENV_ID)))


def test_window_keys_become_actions_and_a_recorded_episode(display, tmp_path) -> None:
    session, recorded = _run_session("keyboard", display, tmp_path)
    assert session == {"episodes": 1, "last_episode": 2, "shown": [128, 128, 3]}, "n drops episode 1, Esc ends 2"
    assert len(recorded) == 12
    assert list(recorded.interventions) == [False] * 3 + [True] * 4 + [False] * 5
    assert np.all(recorded.actions[3:7, 0] > 0) and np.all(recorded.actions[:3] == 0)


def test_spacemouse_drives_through_the_window(display, tmp_path) -> None:
    session, recorded = _run_session("spacemouse", display, tmp_path)
    assert session["episodes"] == 1
    assert list(recorded.interventions) == [False, False, True, True, True, False, False, False]
    assert np.all(recorded.actions[2:5, 1] > 0)


def test_an_egl_process_refuses_an_x11_window_clearly(display) -> None:
    if os.environ.get("MUJOCO_GL") != "egl":
        pytest.skip("this test process does not render through EGL")
    with pytest.raises(SystemExit, match="MUJOCO_GL=egl.*MUJOCO_GL unset"):
        teleop.TeleopWindow()


def _window_id(display: str, timeout: float = 90.0, process: subprocess.Popen | None = None) -> str:
    """The teleop window's X id, once it exists (xdotool's --name misses SDL's UTF-8 titles; match names).

    :param process: the process that opens the window: when it exits first, its output is the error."""
    env = {**os.environ, "DISPLAY": display}
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if process is not None and process.poll() is not None:
            raise AssertionError(f"the teleop process exited ({process.returncode}) before its window appeared:\n"
                                 f"{process.communicate()[0]}")
        ids = subprocess.run(["xdotool", "search", "--class", "."], capture_output=True, text=True, env=env).stdout
        for window in ids.split():
            name = subprocess.run(["xdotool", "getwindowname", window], capture_output=True, text=True, env=env)
            if name.stdout.strip() == teleop.WINDOW_TITLE:
                return window
        time.sleep(0.2)
    output = ""
    if process is not None:  # what it printed while no window appeared
        process.kill()
        output = "; the teleop process printed:\n" + process.communicate()[0]
    raise AssertionError(f"no {teleop.WINDOW_TITLE!r} window appeared within {timeout} s{output}")


def test_the_cli_under_xvfb_takes_real_x_key_events(display, tmp_path) -> None:
    if shutil.which("xdotool") is None:
        pytest.skip("xdotool is missing (apt-get install xdotool): cannot send X key events to the window")
    env = window_process_env(display)
    run = subprocess.Popen([sys.executable, "-m", "share_rl_envs.hil.teleop", "--env", ENV_ID, "--episodes", "1",
                            "--max-steps", "30", "--fps", "10", "--record", str(tmp_path)],
                           env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        window = _window_id(display, process=run)
        xdo = lambda *args: subprocess.run(["xdotool", *args], env=env, check=True, timeout=30)  # noqa: E731
        xdo("windowfocus", window)
        xdo("keydown", "w")
        time.sleep(1.0)
        xdo("keyup", "w")
        output, _ = run.communicate(timeout=120)
    finally:
        if run.poll() is None:
            run.kill()
            run.communicate()
    assert run.returncode == 0, output
    dataset_id = dataset_id_for(ENV_ID, "teleop")
    assert f"load with minari: MINARI_DATASETS_PATH={tmp_path.resolve()} minari show {dataset_id}" in output
    recorded = load_transitions(dataset_id, tmp_path, gym.make(ENV_ID))
    assert len(recorded) == 30 and recorded.truncations[-1]
    assert recorded.interventions.sum() >= 3, output
    assert np.all(recorded.actions[recorded.interventions, 0] > 0)
    assert not recorded.interventions[-1], "released before the end"


def test_spacemouse_not_found_fails_clearly(monkeypatch) -> None:
    monkeypatch.setitem(sys.modules, "pyspacemouse", FakeSpaceMouse(found=False))
    with pytest.raises(RuntimeError, match="no SpaceMouse found"):
        SpaceMouseOperator()


def test_no_display_says_how_to_get_one(monkeypatch) -> None:
    for name in ("DISPLAY", "WAYLAND_DISPLAY", "SDL_VIDEODRIVER"):
        monkeypatch.delenv(name, raising=False)
    with pytest.raises(SystemExit, match="no display: set DISPLAY or run under xvfb-run"):
        teleop.main([])
    with pytest.raises(SystemExit, match="no display: set DISPLAY or run under xvfb-run"):
        teleop.TeleopWindow()


def test_a_display_that_does_not_answer_says_so(monkeypatch) -> None:
    pytest.importorskip("pygame", reason="the teleop window needs pygame (pip install 'pygame>=2.5')")
    monkeypatch.setenv("DISPLAY", ":4321")
    monkeypatch.delenv("SDL_VIDEODRIVER", raising=False)
    monkeypatch.delenv("MUJOCO_GL", raising=False)  # this process's EGL choice would be refused first
    with pytest.raises(SystemExit, match="no display: set DISPLAY or run under xvfb-run"):
        teleop.TeleopWindow()


def test_without_pygame_the_window_names_the_install_and_nothing_else_needs_it(monkeypatch) -> None:
    monkeypatch.setenv("DISPLAY", ":0")
    monkeypatch.setitem(sys.modules, "pygame", None)  # makes `import pygame` fail
    with pytest.raises(SystemExit, match=r'pip install "pygame>=2.5"'):
        teleop.TeleopWindow()
    code = ("import sys; import share_rl_envs.hil.teleop, share_rl_envs.hil.devices, share_rl_envs.hil.generate; "
            "assert 'pygame' not in sys.modules")
    subprocess.run([sys.executable, "-c", code], check=True, timeout=120)


def test_recording_onto_an_existing_dataset_fails_before_the_session(tmp_path, monkeypatch, capsys) -> None:
    monkeypatch.setenv("DISPLAY", ":0")
    (tmp_path / dataset_id_for(ENV_ID, "teleop")).mkdir(parents=True)
    with pytest.raises(SystemExit):
        teleop.main(["--record", str(tmp_path)])
    assert "--overwrite" in capsys.readouterr().err
