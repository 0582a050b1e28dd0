"""The documented command: SHaRe-RL on HanDD-AMP with 2 local Ray actors, checkpointed and resumed."""

from __future__ import annotations

import json

import pytest

from share_rl_algos.baselines import make_baseline, make_env
from share_rl_algos.common.checkpoint import has_checkpoint, save_checkpoint
from share_rl_algos.distributed.train import BASELINE, main, run_inputs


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


def _saved_run(folder, inputs: dict | None = None, **kwargs) -> None:
    """A checkpoint of the command's learner (no vision), as a run of it leaves one, with ``kwargs`` over its own."""
    model = make_baseline(BASELINE, make_env(BASELINE, vision=False), buffer_size=200, learning_starts=100, **kwargs)
    save_checkpoint(model, folder, {"policy_version": 3, "inputs": inputs if inputs is not None else run_inputs(False)})


COMMON = ["--no-vision", "--demos", "0", "--total-steps", "0"]  # nothing to train: no Ray needed


def test_train_command_refuses_to_overwrite_a_run_unless_told(tmp_path, capsys) -> None:
    _saved_run(tmp_path)
    with pytest.raises(SystemExit):
        main([*COMMON, "--run-dir", str(tmp_path)])
    assert "already holds a run; pass --resume" in capsys.readouterr().err
    assert has_checkpoint(tmp_path), "the refused command left the checkpoint alone"


def test_a_checkpoint_of_todays_learner_resumes(tmp_path, capsys) -> None:
    _saved_run(tmp_path)
    main([*COMMON, "--run-dir", str(tmp_path), "--resume"])
    assert f"resumed {tmp_path} at 0 steps (policy v3)" in capsys.readouterr().out


def test_restart_starts_the_run_over(tmp_path, capsys) -> None:
    _saved_run(tmp_path)
    main([*COMMON, "--run-dir", str(tmp_path), "--restart"])
    out = capsys.readouterr().out
    assert "resumed" not in out and not has_checkpoint(tmp_path), "the old checkpoint is gone, nothing trained yet"


@pytest.mark.parametrize("kwargs, inputs, changed", [
    # the actor-spread bound before SHaRe-RL's own
    ({"policy_kwargs": {"log_std_max": 2.0}}, None, "(log_std_max: trained with 2.0, now 0.0)"),
    ({}, {**run_inputs(False), "env_id": "ShareRL/HanDD-AMP-v2"},
     f"(env_id: trained with 'ShareRL/HanDD-AMP-v2', now '{run_inputs(False)['env_id']}')"),
])
def test_train_command_refuses_a_checkpoint_trained_with_other_settings(tmp_path, capsys, kwargs, inputs,
                                                                       changed) -> None:
    _saved_run(tmp_path, inputs, **kwargs)
    with pytest.raises(SystemExit):
        main([*COMMON, "--run-dir", str(tmp_path), "--resume"])
    err = capsys.readouterr().err
    assert "cannot be resumed" in err and changed in err and "--restart" in err
    assert has_checkpoint(tmp_path)
