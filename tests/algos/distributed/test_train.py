"""The documented command: SHaRe-RL on HanDD-AMP with 2 local Ray actors, checkpointed and resumed."""

from __future__ import annotations

import json

import pytest

ray = pytest.importorskip("ray")


@pytest.mark.slow
def test_train_command_runs_and_resumes(tmp_path, capsys) -> None:
    from share_rl_algos.distributed.train import main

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
