"""Callbacks: task metrics per episode, and atomic whole-state checkpoints that a killed run resumes from."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback


class TaskMetricsCallback(BaseCallback):
    """Log ShareRL task metrics per finished training episode and per env step / wall time.

    Records ``rollout/success_rate``, ``rollout/cycle_time_s``, ``rollout/intervention_rate``
    (rolling over the last ``window`` episodes) to SB3's logger (TensorBoard, CSV, stdout),
    and keeps ``self.episodes`` (one dict per episode: env step, success, cycle time, rate).

    :param window: episodes in the rolling means.
    """

    def __init__(self, window: int = 20, verbose: int = 0) -> None:
        super().__init__(verbose)
        self.window = window
        self.episodes: list[dict] = []

    def _on_step(self) -> bool:
        for info, done in zip(self.locals["infos"], self.locals["dones"]):
            if not done:
                continue
            stats = info.get("episode_interventions", {})
            self.episodes.append({
                "env_steps": int(self.num_timesteps),
                "success": bool(info.get("is_success", False)),
                "cycle_time_s": float(info.get("cycle_time", np.nan)),
                "intervention_rate": float(stats.get("rate", 0.0)),
            })
            recent = self.episodes[-self.window:]
            self.logger.record("rollout/success_rate", float(np.mean([e["success"] for e in recent])))
            ok = [e["cycle_time_s"] for e in recent if e["success"]]
            if ok:
                self.logger.record("rollout/cycle_time_s", float(np.mean(ok)))
            self.logger.record("rollout/intervention_rate", float(np.mean([e["intervention_rate"] for e in recent])))
        return True


class CheckpointCallback(BaseCallback):
    """Every ``save_freq`` env steps: model, replay buffer (demo + online) and ``extra_state()``.

    Each file is written to a temporary name and renamed, so a run killed mid-write leaves the
    previous checkpoint intact. Resume with :func:`resume`.

    :param save_freq: env steps between checkpoints.
    :param path: checkpoint folder.
    :param extra_state: optional callable returning a JSON-serializable dict (histories, counters).
    """

    def __init__(self, save_freq: int, path: str | Path, extra_state=None, verbose: int = 0) -> None:
        super().__init__(verbose)
        if save_freq < 1:
            raise ValueError(f"save_freq must be >= 1, got {save_freq}")
        self.save_freq, self.path, self.extra_state = save_freq, Path(path), extra_state
        self._last = 0

    def _on_step(self) -> bool:
        return True

    def _on_rollout_end(self) -> None:
        # After SB3 stored the step's transitions (on_step runs before), so the buffer is complete.
        if self.num_timesteps // self.save_freq > self._last // self.save_freq:
            save_checkpoint(self.model, self.path, self.extra_state() if self.extra_state else None)
            self._last = self.num_timesteps


def write_atomically(write, target: Path) -> None:
    """``write(tmp_path)``, then rename onto ``target``: a reader never sees half a file."""
    tmp = target.with_name(target.name + ".tmp")
    write(tmp)
    produced = tmp if tmp.exists() else tmp.with_name(tmp.name + ".zip")  # SB3 may append .zip
    os.replace(produced, target)


def save_checkpoint(model, path: str | Path, extra: dict | None = None) -> Path:
    """Write ``model.zip``, ``buffer.pkl`` and ``state.json`` under ``path`` atomically."""
    path = Path(path)
    path.mkdir(parents=True, exist_ok=True)
    write_atomically(lambda p: model.save(p), path / "model.zip")
    if getattr(model, "replay_buffer", None) is not None:
        write_atomically(lambda p: model.save_replay_buffer(p), path / "buffer.pkl")
    state = {"num_timesteps": int(model.num_timesteps), **(extra or {})}
    write_atomically(lambda p: p.write_text(json.dumps(state)), path / "state.json")
    return path


def resume(algorithm, path: str | Path, env, **load_kwargs):
    """Load a :func:`save_checkpoint` folder: ``(model, extra state)``; continue with
    ``model.learn(remaining, reset_num_timesteps=False)``."""
    path = Path(path)
    if not (path / "model.zip").is_file():
        raise FileNotFoundError(f"no checkpoint at {path} (expected model.zip, buffer.pkl, state.json)")
    model = algorithm.load(path / "model.zip", env=env, **load_kwargs)
    if (path / "buffer.pkl").is_file():
        model.load_replay_buffer(path / "buffer.pkl")
    state = json.loads((path / "state.json").read_text()) if (path / "state.json").is_file() else {}
    return model, state
