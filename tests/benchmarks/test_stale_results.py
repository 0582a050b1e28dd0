"""Regression tests from the review of the v2 change: committed results must describe the code that is committed.

- ``benchmarks/quick_learning.py`` trains on the newest env (``make_env``) but wrote ``"ShareRL/HanDD-AMP-v1"``
  into every record.
- ``collision_test.json`` (git_rev 3d026c5) predates the position-target interpolation (3c92ba9); it records
  a 161 N impact and a 0.05 s settle time where the committed physics gives ~12 N and 0.14 s, and
  docs/physics.md quotes the new numbers that no JSON holds.
"""

from __future__ import annotations

import json

import pytest

from benchmarks import collision_test, quick_learning
from share_rl.results import RESULTS_DIR
from share_rl_algos.baselines import env_id


def test_quick_learning_records_the_env_it_trains_on(tmp_path, monkeypatch) -> None:
    import share_rl.results as results

    monkeypatch.setattr(results, "RESULTS_DIR", tmp_path)
    quick_learning.record_curve(False, 0, 1.0, [{"env_steps": 1000, "success_rate": 0.0}])
    records = json.loads((tmp_path / "quick_learning.json").read_text())["records"]
    assert {r["env_id"] for r in records} == {env_id("SHaRe-RL")}


def test_the_committed_collision_test_matches_the_committed_physics() -> None:
    committed = json.loads((RESULTS_DIR / "collision_test.json").read_text())["records"]
    record = next(r for r in committed if (r["limiter"], r["sensor_noise"], r["wrist"]) == ("adaptive", False, "sim"))
    fresh = collision_test.run_case(collision_test.Case("adaptive", False, "sim"))
    assert record["peak_N"] == pytest.approx(fresh["peak_N"], rel=0.05)
    assert record["settle_time_s"] == pytest.approx(fresh["settle_time_s"], abs=0.015)
