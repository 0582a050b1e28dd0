"""The temperature experiment: the training trace reader, and run/collect on a tiny budget."""

from __future__ import annotations

import json

from benchmarks import temperature
from share_rl.harness import train
from share_rl_algos import RLPD


def test_training_trace_reads_alpha_q_and_bc_loss_and_skips_rows_without_an_update(tmp_path):
    csv = tmp_path / "progress.csv"
    csv.write_text("time/total_timesteps,train/ent_coef,train/q_mean,train/bc_nll,rollout/success_rate\n"
                   "90,,,,0.0\n"
                   "360,0.0097,0.055,-0.24,0.0\n"
                   "709,0.0105,,-0.26,0.5\n")
    assert temperature.training_trace(csv) == [
        {"env_steps": 360, "alpha": 0.0097, "q_mean": 0.055, "bc_nll": -0.24},
        {"env_steps": 709, "alpha": 0.0105, "q_mean": None, "bc_nll": -0.26},
    ]
    assert temperature.training_trace(tmp_path / "missing.csv") == []


def test_tiny_temperature_end_to_end_trains_the_arm_and_its_base(tmp_path):
    runs, out = tmp_path / "runs", tmp_path / "results"
    arm = "SHaRe-RL_no-interventions_fixed-temperature"
    temperature.main(["--profile", "tiny", "--seeds", "0", "--jobs", "1", "--arms", arm, "--run-root", str(runs),
                      "--results-dir", str(out)])
    records = {r["variant"]: r for r in json.loads((out / "temperature.json").read_text())["records"]}
    base = "SHaRe-RL_no-interventions_auto-temperature"
    assert set(records) == {arm, base}
    assert records[arm]["changes"] == {"ent_coef": 0.01} and records[arm]["base"] == base
    assert records[base]["changes"] == {"ent_coef_max": None}
    for r in records.values():
        assert r["curve"] and 0.0 <= r["peak_success_rate"] <= 1.0 and isinstance(r["training"], list)
    assert RLPD.load(train.run_dir(arm, 0, "tiny", runs) / "model.zip", device="cpu").ent_coef_optimizer is None
    assert RLPD.load(train.run_dir(base, 0, "tiny", runs) / "model.zip", device="cpu").ent_coef_optimizer is not None
    assert (out / "temperature_tiny.png").stat().st_size > 10_000
