"""Checkpoints resume a run with buffers intact; task metrics are logged per episode."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import share_rl_envs  # noqa: F401
from share_rl_algos import RLPD, DemoOnlineReplayBuffer
from share_rl_algos.common.callbacks import CheckpointCallback, TaskMetricsCallback, resume, save_checkpoint
from share_rl_envs.hil import InterventionWrapper, ScriptedOperator


def test_checkpoint_resume_round_trip(tmp_path) -> None:
    env = gym.make("Pendulum-v1")
    model = RLPD("MlpPolicy", env, replay_buffer_class=DemoOnlineReplayBuffer, buffer_size=500, learning_starts=20)
    model.replay_buffer.add_demo_transitions(np.zeros((5, 3)), np.zeros((5, 3)), np.zeros((5, 1)), np.zeros(5),
                                             np.zeros(5, bool))
    model.learn(60, callback=CheckpointCallback(30, tmp_path / "ckpt", extra_state=lambda: {"note": "x"}))
    assert not list((tmp_path / "ckpt").glob("*.tmp*")), "no temp files left behind"
    loaded, state = resume(RLPD, tmp_path / "ckpt", env)
    assert state == {"num_timesteps": 60, "note": "x"}
    assert loaded.replay_buffer.online_size == 60 and loaded.replay_buffer.demo_size == 5
    loaded.learn(20, reset_num_timesteps=False)
    assert loaded.num_timesteps == 80
    with pytest.raises(FileNotFoundError, match="no checkpoint"):
        resume(RLPD, tmp_path / "nothing", env)


def test_interrupted_write_keeps_the_previous_checkpoint(tmp_path, monkeypatch) -> None:
    env = gym.make("Pendulum-v1")
    model = RLPD("MlpPolicy", env, buffer_size=100, learning_starts=10)
    model.learn(15)
    save_checkpoint(model, tmp_path)
    before = (tmp_path / "model.zip").read_bytes()

    def crash(*args, **kwargs):
        raise KeyboardInterrupt("killed mid-write")

    monkeypatch.setattr(model, "save_replay_buffer", crash)
    with pytest.raises(KeyboardInterrupt):
        save_checkpoint(model, tmp_path)
    assert (tmp_path / "buffer.pkl").is_file()
    loaded, state = resume(RLPD, tmp_path, env)  # the previous checkpoint, whole
    assert (tmp_path / "model.zip").read_bytes() == before and state["num_timesteps"] == loaded.num_timesteps == 15
    assert not list(tmp_path.glob("*.new")), "the unfinished save's files are gone"


def test_task_metrics_are_logged_per_episode() -> None:
    env = InterventionWrapper(gym.make("ShareRL/HanDD-AMP-v3", vision=False, max_episode_steps=5),
                              ScriptedOperator("expert"))
    model = RLPD("MultiInputPolicy", env, buffer_size=200, learning_starts=1000, seed=0)
    metrics = TaskMetricsCallback()
    model.learn(12, callback=metrics)
    # episodes end after at most 5 steps (earlier when the approach already lands the plug in the slot)
    steps = [e["env_steps"] for e in metrics.episodes]
    assert len(steps) >= 2 and all(0 < b - a <= 5 for a, b in zip([0] + steps, steps))
    assert all(e["intervention_rate"] == 1.0 for e in metrics.episodes)
