"""The encoder probe's procedural read-out frames: new connectors every few frames, never the held-out ones."""

from __future__ import annotations

import numpy as np

from benchmarks.encoder_probe import collect_near_slot_procedural


def test_procedural_frames_draw_a_new_connector_every_per_connector_frames() -> None:
    images, labels, drawn = collect_near_slot_procedural(5, seed=3, per_connector=2, size=32)
    assert drawn == 3 and images.shape == (5, 32, 32, 3) and labels.shape == (5, 3)
    assert images.std() > 0, "frames were rendered"
    # near-slot poses: x, y ~ N(0, 1 mm), yaw ~ N(0, 2 deg)
    assert np.abs(labels[:, :2]).max() < 5.0 and np.abs(labels[:, 2]).max() < 10.0
    again = collect_near_slot_procedural(5, seed=3, per_connector=2, size=32)
    assert np.array_equal(images, again[0]) and np.array_equal(labels, again[1]), "a seed gives the same frames"
