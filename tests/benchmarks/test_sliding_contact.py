"""The sliding-contact measurement: a resting plug reads AMP2's push; without friction sliding does too."""

from __future__ import annotations

import numpy as np
import pytest

from benchmarks.sliding_contact import measure, measure_grasp


@pytest.mark.parametrize("motion", ["rest", "slide_x"])
def test_a_plug_resting_or_sliding_without_friction_reads_a_steady_push(motion):
    r = measure(motion, "scene" if motion == "rest" else "friction 0", steps=3, settle=3, seed=1000)
    assert r["samples"] == 150  # 3 env steps x 50 physics steps
    assert r["contact_mean_N"] == pytest.approx(2.0, abs=0.1)  # AMP2 pushes z with 2 N (share_rl_envs.tasks.handd_amp)
    assert r["zero_fraction"] == 0.0 and r["contact_peak_N"] < 2.5


def test_touchdowns_are_counted_from_in_air_to_contact():
    from benchmarks.sliding_contact import landing_interval_ms

    contact = np.array([2.0, 0.0, 0.0, 5.0, 0.0, 6.0, 0.0, 0.0, 0.0, 7.0])  # touchdowns at samples 3, 5, 9
    assert landing_interval_ms(contact, 0.002) == pytest.approx(6.0)  # median of 4 and 8 ms
    assert landing_interval_ms(np.full(5, 2.0), 0.002) is None


def test_a_motion_that_ends_before_measuring_names_the_fix():
    with pytest.raises(RuntimeError, match="--settle"):
        measure("slide_x", "scene", steps=1, settle=200, seed=1000)


def test_a_plug_resting_in_a_compliant_grasp_reads_the_push_steadily():
    r = measure_grasp("compliant", "rest", steps=3, settle=5)
    assert r["reading_mean_N"] == pytest.approx(2.0, abs=0.1) and r["reading_std_N"] < 0.1
    assert r["max_penetration_mm"] < 0.03  # well inside the 0.2 mm clearance
