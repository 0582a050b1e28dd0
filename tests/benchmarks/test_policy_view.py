"""benchmarks/policy_view.py: the picture of what the policy sees is drawn from the envs' own cameras."""

from __future__ import annotations

import numpy as np

from benchmarks import policy_view
from share_rl_envs.sim.scene import LOCAL_VIEW


def test_the_views_are_the_full_view_and_the_envs_local_view() -> None:
    full, local = policy_view.views("wide", policy_view.POSES[2])
    assert full.shape == (policy_view.FULL_PX,) * 2 + (3,) and local.shape == (128, 128, 3)
    u, v, side = LOCAL_VIEW
    n = policy_view.FULL_PX
    top, left, width = round((v - side / 2) * n), round((u - side / 2) * n), round(side * n)
    patch = full[top:top + width, left:left + width]  # the marked rectangle: the local view's mean colour
    colour = local.mean((0, 1))
    gap_to_patch, gap_to_full = (np.abs(x.mean((0, 1)) - colour).max() for x in (patch, full))
    assert gap_to_patch < 3.0 and gap_to_full > 3 * gap_to_patch


def test_a_shift_moves_the_image_by_at_most_the_budget() -> None:
    image = np.random.default_rng(0).integers(0, 256, (128, 128, 3), dtype=np.uint8)
    moved, (dy, dx) = policy_view.shifted(image, np.random.default_rng(1))
    assert max(abs(dy), abs(dx)) <= policy_view.MAX_SHIFT and moved.dtype == np.uint8
    np.testing.assert_array_equal(moved[max(dy, 0):128 + min(dy, 0), max(dx, 0):128 + min(dx, 0)],
                                  image[max(-dy, 0):128 + min(-dy, 0), max(-dx, 0):128 + min(-dx, 0)])


def test_the_figure_is_written(tmp_path) -> None:
    out = policy_view.figure(seed=0, out=tmp_path / "policy_view.png")
    assert out.stat().st_size > 50_000
