"""render_mode="human" opens a real window where a display exists, and says how to get one where not."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import pytest

import share_rl_envs  # noqa: F401
from share_rl_envs.viewer import DisplayError
from tests.conftest import window_process_env

REPO = Path(__file__).resolve().parents[2]
_SHOW = """
import gymnasium as gym, share_rl_envs, pygame
env = gym.make("ShareRL/HanDD-AMP-NoVision-v3", render_mode="human", render_size=96)
env.reset(seed=0)
for _ in range(3):
    env.step(env.action_space.sample())
    assert env.render() is None
window = env.unwrapped._window
assert pygame.display.get_surface().get_size() == (96, 96)
assert pygame.display.get_caption()[0] == "ShareRL"
env.close()
assert env.unwrapped._window is None
print("shown")
"""


def test_human_render_opens_a_window(display) -> None:
    done = subprocess.run([sys.executable, "-c", _SHOW], cwd=REPO, env=window_process_env(display),
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0 and "shown" in done.stdout, done.stdout + done.stderr


def test_human_render_without_a_display_says_how_to_get_one(monkeypatch) -> None:
    for name in ("DISPLAY", "WAYLAND_DISPLAY", "SDL_VIDEODRIVER"):
        monkeypatch.delenv(name, raising=False)
    with pytest.raises(DisplayError, match="xvfb-run.*rgb_array"):
        gym.make("ShareRL/HanDD-AMP-NoVision-v3", render_mode="human")
