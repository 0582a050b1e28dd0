"""The encoder probe's procedural read-out frames: new connectors every few frames, never the held-out ones."""

from __future__ import annotations

import numpy as np
import pytest

from benchmarks.encoder_probe import collect_near_slot_procedural
from share_rl_envs.sim.connectors import HANDD
from share_rl_envs.sim.procedural import HELD_OUT, resembles


def test_procedural_frames_draw_a_new_connector_every_per_connector_frames() -> None:
    images, labels, drawn = collect_near_slot_procedural(5, seed=3, per_connector=2, size=32)
    assert len(drawn) == 3 and images.shape == (5, 32, 32, 3) and labels.shape == (5, 3)
    assert images.std() > 0, "frames were rendered"
    # near-slot poses: x, y ~ N(0, 1 mm), yaw ~ N(0, 2 deg)
    assert np.abs(labels[:, :2]).max() < 5.0 and np.abs(labels[:, 2]).max() < 10.0
    again = collect_near_slot_procedural(5, seed=3, per_connector=2, size=32)
    assert np.array_equal(images, again[0]) and np.array_equal(labels, again[1]), "a seed gives the same frames"


def test_procedural_frames_never_show_a_held_out_connector() -> None:
    held_out = (*HELD_OUT, HANDD)  # the probe adds the test connectors it is given
    _, _, drawn = collect_near_slot_procedural(8, seed=0, per_connector=1, size=16, held_out=held_out)
    assert not any(resembles(spec, other) for spec in drawn for other in held_out)


def test_per_connector_must_be_positive() -> None:
    with pytest.raises(ValueError, match="per_connector must be >= 1"):
        collect_near_slot_procedural(4, seed=0, per_connector=0)
