"""Procedural connectors and looks for encoder pretraining: the held-out connectors are never drawn."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from share_rl_envs.sim.connectors import HANDD, TWIN_KEY, WIDE, Key
from share_rl_envs.sim.procedural import HELD_OUT, Looks, random_connector, resembles
from share_rl_envs.sim.scene import SceneConfig, build_model


def test_the_held_out_connectors_are_wide_and_twin_key_and_resemble_themselves():
    assert {c.name for c in HELD_OUT} == {"wide", "twin_key"}
    assert resembles(WIDE, WIDE) and resembles(TWIN_KEY, TWIN_KEY)
    assert not resembles(HANDD, WIDE) and not resembles(HANDD, TWIN_KEY)
    # Wide's footprint with another key still counts as Wide; its keying on another footprint too
    assert resembles(dataclasses.replace(WIDE, keys=(Key("-x", 0.0),)), WIDE)
    assert resembles(dataclasses.replace(HANDD, keys=WIDE.keys), WIDE)


def test_drawn_connectors_never_resemble_a_held_out_one_and_vary():
    rng = np.random.default_rng(0)
    drawn = [random_connector(rng) for _ in range(300)]
    assert not any(resembles(c, h) for c in drawn for h in HELD_OUT)
    sizes = np.array([(c.size_x, c.size_y, c.depth) for c in drawn])
    assert sizes[:, 0].min() < 26e-3 and sizes[:, 0].max() > 46e-3  # the footprints span the ranges
    assert {len(c.keys) for c in drawn} == {1, 2}
    assert {k.face for c in drawn for k in c.keys} == {"+x", "-x", "+y", "-y"}
    for c in drawn:  # a latch never shares a face with a key (ConnectorSpec refuses that)
        assert c.latches[0].face not in {k.face for k in c.keys}


def test_drawn_connectors_build_and_the_draw_is_seeded():
    rng = np.random.default_rng(1)
    for _ in range(5):
        model = build_model(SceneConfig(connector=random_connector(rng)))
        assert model.nbody > 3
    assert random_connector(np.random.default_rng(7)) == random_connector(np.random.default_rng(7))
    with pytest.raises(RuntimeError, match="loosen Resemblance"):
        random_connector(np.random.default_rng(0), held_out=(HANDD,), max_tries=0)


def test_looks_change_the_visual_model_only_and_restore():
    model = build_model(SceneConfig())
    before = {k: getattr(model, k).copy() for k in ("mat_rgba", "light_pos", "cam_pos", "cam_intrinsic", "geom_size")}
    looks = Looks(model, keep_default=0.0)
    assert looks.apply(np.random.default_rng(0))
    assert not np.allclose(model.mat_rgba, before["mat_rgba"]) and not np.allclose(model.cam_pos, before["cam_pos"])
    assert np.array_equal(model.geom_size, before["geom_size"])  # the geometry (physics) is untouched
    looks.restore()
    for key, value in before.items():
        assert np.array_equal(getattr(model, key), value), key
    assert not Looks(model, keep_default=1.0).apply(np.random.default_rng(0))
    assert np.array_equal(model.mat_rgba, before["mat_rgba"])
