"""The sliding-contact measurement: a resting plug reads AMP2's push; without friction sliding does too."""

from __future__ import annotations

import pytest

from benchmarks.sliding_contact import measure


@pytest.mark.parametrize("motion", ["rest", "slide_x"])
def test_a_plug_resting_or_sliding_without_friction_reads_a_steady_push(motion):
    r = measure(motion, friction=0.3 if motion == "rest" else 0.0, steps=3, settle=3, seed=1000)
    assert r["samples"] == 150  # 3 env steps x 50 physics steps
    assert r["contact_mean_N"] == pytest.approx(2.0, abs=0.1)  # AMP2 pushes z with 2 N (share_rl_envs.tasks.handd_amp)
    assert r["zero_fraction"] == 0.0 and r["contact_peak_N"] < 2.5
