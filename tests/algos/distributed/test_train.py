"""The documented command: SHaRe-RL on HanDD-AMP with 2 local Ray actors, checkpointed and resumed."""

from __future__ import annotations

import json

import pytest

from share_rl_algos.baselines import make_baseline, make_env
from share_rl_algos.common.checkpoint import has_checkpoint, save_checkpoint
from share_rl_algos.distributed.train import BASELINE, main


@pytest.mark.slow
def test_train_command_runs_and_resumes(tmp_path, capsys) -> None:
    ray = pytest.importorskip("ray")

    common = ["--actors", "2", "--no-vision", "--demos", "0", "--run-dir", str(tmp_path), "--checkpoint-every", "60",
              "--log-every", "60"]
    try:
        main([*common, "--total-steps", "120"])
        first = json.loads((tmp_path / "state.json").read_text())
        main([*common, "--total-steps", str(first["num_timesteps"] + 60), "--resume"])
    finally:
        ray.shutdown()
    state = json.loads((tmp_path / "state.json").read_text())
    out = capsys.readouterr().out
    assert first["num_timesteps"] >= 120 and f"resumed {tmp_path} at {first['num_timesteps']} steps" in out
    assert f"(policy v{first['policy_version']})" in out, "the version counter continues from the checkpoint"
    # the resumed run trained and continued the first run's counters (fresh actors: a second incarnation each)
    assert state["num_timesteps"] >= first["num_timesteps"] + 60
    assert state["distributed"]["committed_steps"] == state["num_timesteps"]
    assert all(len(x) >= 2 for x in state["distributed"]["incarnations"])
    assert "steps 60 episodes" in out


def _saved_run(folder, **kwargs) -> None:
    """A checkpoint of the script's learner (no vision), as a run of it leaves one, with ``kwargs`` over its own."""
    model = make_baseline(BASELINE, make_env(BASELINE, vision=False), buffer_size=200, learning_starts=100, **kwargs)
    save_checkpoint(model, folder, {"policy_version": 0})


def test_train_command_refuses_to_overwrite_a_run_unless_told(tmp_path, capsys) -> None:
    _saved_run(tmp_path)
    with pytest.raises(SystemExit):
        main(["--no-vision", "--demos", "0", "--run-dir", str(tmp_path), "--total-steps", "10"])
    assert "already holds a run; pass --resume" in capsys.readouterr().err
    assert has_checkpoint(tmp_path), "the refused command left the checkpoint alone"


def test_train_command_refuses_a_checkpoint_trained_with_other_settings(tmp_path) -> None:
    _saved_run(tmp_path, policy_kwargs={"log_std_max": 2.0})  # the actor-spread bound before SHaRe-RL's own
    with pytest.raises(ValueError, match=r"log_std_max: trained with 2\.0, now 0\.0.*--restart"):
        main(["--no-vision", "--demos", "0", "--run-dir", str(tmp_path), "--total-steps", "10", "--resume"])
    assert has_checkpoint(tmp_path)


def test_a_checkpoint_of_todays_learner_is_resumable(tmp_path) -> None:
    from share_rl_algos.distributed.train import check_resumable

    env = make_env(BASELINE, vision=False)
    check_resumable(make_baseline(BASELINE, env, buffer_size=200, learning_starts=100), env, 0, tmp_path)
