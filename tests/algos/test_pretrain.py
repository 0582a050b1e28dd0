"""Encoder pretraining data: local views of HanDD and drawn connectors, never the held-out ones."""

from __future__ import annotations

import numpy as np

from share_rl_algos.vision.pretrain import amp2_pose, collect_procedural


def test_procedural_frames_are_local_views_with_pose_labels_and_a_recipe():
    images, labels, recipe = collect_procedural(24, seed=0, size=64, handd_share=0.25, per_connector=6)
    assert images.shape == (24, 64, 64, 3) and images.dtype == np.uint8
    assert labels.shape == (24, 4) and np.isfinite(labels).all()
    assert recipe["held_out"] == ["wide", "twin_key"] and recipe["data"] == "procedural"
    assert 2 <= recipe["procedural_connectors"] <= 4
    assert len({img.tobytes() for img in images}) == 24  # every frame differs (pose, looks, connector)
    again, labels_again, _ = collect_procedural(24, seed=0, size=64, handd_share=0.25, per_connector=6)
    assert np.array_equal(again, images) and np.array_equal(labels_again, labels)


def test_amp2_poses_are_inside_the_slot_only_when_aligned():
    rng = np.random.default_rng(0)
    for _ in range(500):
        (x, y, z), rot = amp2_pose(rng)
        if z < 0:
            assert abs(x) < 1e-3 and abs(y) < 1e-3 and abs(np.degrees(rot[2])) < 3
        else:
            assert -10e-3 <= x <= 32e-3
