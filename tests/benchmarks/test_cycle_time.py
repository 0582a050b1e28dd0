"""The cycle-time experiment: its arms reach the algorithm, and run/collect works on a tiny budget."""

from __future__ import annotations

import json

from benchmarks import cycle_time
from share_rl.harness import train
from share_rl_algos import RLPD


def test_tiny_cycle_time_end_to_end(tmp_path):
    runs, out = tmp_path / "runs", tmp_path / "results"
    cycle_time.main(["--profile", "tiny", "--seeds", "0", "--jobs", "1", "--run-root", str(runs),
                     "--results-dir", str(out)])
    records = json.loads((out / "cycle_time.json").read_text())["records"]
    assert sorted(r["variant"] for r in records) == sorted(cycle_time.ARMS)
    human = json.loads((train.run_dir("Human", 0, "tiny", runs) / "result.json").read_text())
    for r in records:
        assert r["expert_cycle_time_s"] == human["cycle_time_s"] and r["curve"]
        model = RLPD.load(train.run_dir(r["variant"], 0, "tiny", runs) / "model.zip", device="cpu")
        for key, value in r["changes"].items():
            assert getattr(model, key) == value  # the arm's setting reached the algorithm
    changes = {r["variant"]: r["changes"] for r in records}
    assert changes == {"SHaRe-RL_auto-temperature": {"ent_coef_max": None},
                       "SHaRe-RL_fixed-temperature": {"ent_coef": 0.01},
                       "SHaRe-RL_fixed-temperature_gamma-0.97": {"gamma": 0.97}}
    bases = {r["variant"]: r["base"] for r in records}
    assert bases["SHaRe-RL_fixed-temperature_gamma-0.97"] == "SHaRe-RL_fixed-temperature"
    assert bases["SHaRe-RL_auto-temperature"] == "SHaRe-RL_wide-std"  # the row before its spread was bounded
    for arm in ("SHaRe-RL_fixed-temperature", "SHaRe-RL_fixed-temperature_gamma-0.97"):
        fixed = RLPD.load(train.run_dir(arm, 0, "tiny", runs) / "model.zip", device="cpu")
        assert fixed.ent_coef_optimizer is None, arm  # not tuned (the gamma arm inherits its base's alpha)
    auto = RLPD.load(train.run_dir("SHaRe-RL_auto-temperature", 0, "tiny", runs) / "model.zip", device="cpu")
    assert auto.ent_coef_optimizer is not None and auto.ent_coef_max is None and auto.gamma == 0.99
    assert (out / "cycle_time_tiny.png").stat().st_size > 10_000
