"""Contact physics of the insertion scene: what the connectors promise (share_rl_envs/sim/connectors.py).

Speeds stay at or below the ones the paper's primitives use (approach 10 mm/s,
snap-in 1 mm/s, pushes of a few N from near contact): MuJoCo's soft contacts
penetrate about ``0.37 * v * timeconst`` on impact, so a 0.2 m/s slam would
exceed the bound asserted here (see ``share_rl_envs.sim.scene``).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from share_rl_envs.core.controller import ControllerGains, HybridCommand
from share_rl_envs.sim.connectors import CONNECTORS

from .conftest import F, P, V, hold, make_sim

#: Documented penetration bound (m).
MAX_PENETRATION = 0.05e-3


def push_down(sim, approach_speed: float = 10e-3, push_speed: float = 1e-3, switch_depth: float = 10e-3,
              steps: int = 150) -> float:
    """Approach at ``approach_speed``, then push at constant ``push_speed`` until latched (MP1 + MP3)."""
    deepest = 0.0
    for _ in range(steps):
        speed = approach_speed if sim.insertion_depth() < switch_depth else push_speed
        deepest = max(deepest, hold(sim, HybridCommand((P, P, V, P, P, P), (0, 0, -speed, 0, 0, 0)), steps=1))
        if sim.is_latched():
            break
    return deepest


@pytest.mark.parametrize("connector", sorted(CONNECTORS))
@pytest.mark.parametrize("clearance", [0.2e-3, 0.3e-3, 0.4e-3])
def test_aligned_plug_under_constant_push_inserts_and_latches(connector: str, clearance: float) -> None:
    sim = make_sim(connector, clearance)
    sim.reset((0.0, 0.0, 0.5e-3))
    deepest = push_down(sim)
    assert sim.is_latched()
    deepest = max(deepest, hold(sim, HybridCommand((P, P, V, P, P, P), (0, 0, -1e-3, 0, 0, 0)), steps=5))
    assert sim.insertion_depth() == pytest.approx(sim.connector.depth, abs=0.1e-3)
    assert sim.is_latched()
    assert deepest < MAX_PENETRATION


@pytest.mark.parametrize("connector", sorted(CONNECTORS))
def test_constant_force_push_inserts_and_latches(connector: str) -> None:
    sim = make_sim(connector)
    sim.reset((0.0, 0.0, 0.5e-3))
    # Compliant in x, y; rotations held; 12 N down (above every variant's snap-in peak, 6-11 N), at
    # most 10 mm/s in free space (SimConfig.force_speed_limit): 20 mm take 2 s.
    deepest = hold(sim, HybridCommand((F, F, F, P, P, P), (0, 0, -12.0, 0, 0, 0)), steps=30)
    assert sim.is_latched()
    assert deepest < 0.1e-3


def test_latch_needs_extra_force_and_then_holds(handd_sim) -> None:
    sim = handd_sim
    sim.reset((0.0, 0.0, 0.5e-3))
    hold(sim, HybridCommand((F, F, F, P, P, P), (0, 0, -2.0, 0, 0, 0)), steps=40)
    stalled = sim.insertion_depth()
    # 2 N (the AMP's push) stops on the latch hooks short of full depth ...
    assert 10e-3 < stalled < sim.connector.depth - 2e-3
    assert not sim.is_latched()
    # ... the slow snap-in move (MP3: 1 mm/s down) pushes it past them ...
    push_down(sim)
    assert sim.is_latched()
    # ... and once latched, a 5 N pull only takes up the notch's play: the hook holds it.
    hold(sim, HybridCommand((F, F, F, P, P, P), (0, 0, 5.0, 0, 0, 0)), steps=10)
    assert sim.latches_engaged()
    assert sim.insertion_depth() > sim.connector.depth - sim.connector.notch_below - 0.1e-3


@pytest.mark.parametrize("axis", [0, 1], ids=["offset_x", "offset_y"])
def test_lateral_offset_without_chamfer_catches_then_correction_gets_in(axis: int) -> None:
    sim = make_sim(chamfer=0.0)
    offset = [0.0, 0.0]
    offset[axis] = 0.5e-3
    sim.reset((offset[0], offset[1], 0.5e-3))
    deepest = hold(sim, HybridCommand((P, P, F, P, P, P), (offset[0], offset[1], -5.0, 0, 0, 0)), steps=20)
    assert sim.insertion_depth() < 0.2e-3, "the plug must catch on the slot edge"
    assert sim.contact_wrench()[2] == pytest.approx(5.0, abs=0.3), "the edge carries the push"
    # Correction: less push and a lateral move onto the slot axis.
    deepest = max(deepest, hold(sim, HybridCommand((P, P, F, P, P, P), (0, 0, -1.0, 0, 0, 0)), steps=40))
    assert sim.insertion_depth() > 10e-3
    assert deepest < MAX_PENETRATION


def predicted_wedge_depth(width: float, clearance: float, chamfer: float, tilt: float) -> float:
    """Tip-centre depth at which a plug tilted by ``tilt`` jams between two walls (two-point contact).

    The lower tip corner touches one wall, the opposite face touches the other wall's
    top edge (at the chamfer's lower edge): ``w cos(t) + v sin(t) = w + 2c`` gives the
    length ``v`` of that face below the edge, and the tip centre sits
    ``v cos(t) - (w/2) sin(t)`` below the edge.
    """
    v = (width + 2 * clearance - width * math.cos(tilt)) / math.sin(tilt)
    return chamfer + v * math.cos(tilt) - width / 2 * math.sin(tilt)


@pytest.mark.parametrize("tilt_deg", [2.0, 3.0, 5.0])
def test_tilted_plug_wedges_at_the_geometric_depth(tilt_deg: float) -> None:
    # Tilt about y (b), so the jam happens across the 34 mm plain x-faces. The authors' stiffer
    # rotational gain (100 Nm/rad) holds the tilt; the default 20 Nm/rad gives way by ~0.5 deg.
    stiff = ControllerGains(np.array([2500.0] * 3 + [100.0] * 3), np.array([120.0] * 3 + [3.0] * 3),
                            ControllerGains.default().kd_force)
    sim = make_sim(chamfer=0.0, gains=stiff)
    tilt = math.radians(tilt_deg)
    sim.reset((0.0, 0.0, 0.5e-3), (0.0, tilt, 0.0))
    deepest = hold(sim, HybridCommand((F, F, F, P, P, P), (0, 0, -5.0, 0, tilt, 0)), steps=30)
    held_tilt = sim.tcp_pose6()[4]  # compliance still gives way a little: predict from the held tilt
    assert held_tilt > math.radians(tilt_deg - 0.3)
    expected = predicted_wedge_depth(sim.connector.size_x, 0.2e-3, 0.0, held_tilt)
    assert sim.insertion_depth() == pytest.approx(expected, abs=0.3e-3)
    assert sim.insertion_depth() < sim.connector.depth - 4e-3
    assert not sim.is_latched()
    assert deepest < MAX_PENETRATION


@pytest.mark.parametrize("connector", sorted(CONNECTORS))
@pytest.mark.parametrize("turn_deg", [90.0, 180.0])
def test_rotation_that_violates_the_keying_never_inserts(connector: str, turn_deg: float) -> None:
    sim = make_sim(connector)
    turn = math.radians(turn_deg)
    sim.reset((0.0, 0.0, 0.5e-3), (0.0, 0.0, turn))
    deepest = hold(sim, HybridCommand((F, F, F, P, P, P), (0, 0, -5.0, 0, 0, turn)), steps=30)
    # At most the key rib's lead-in (its lower end sits above the plug tip) enters.
    max_key_start = max((key.start for key in sim.connector.keys), default=0.0)
    assert sim.insertion_depth() < max_key_start + sim.config.scene.chamfer + 0.5e-3
    assert not sim.is_latched()
    assert deepest < MAX_PENETRATION


def test_correct_keying_with_small_rotation_error_still_inserts(handd_sim) -> None:
    sim = handd_sim
    sim.reset((0.0, 0.0, 0.5e-3), (0.0, 0.0, math.radians(0.3)))
    hold(sim, HybridCommand((F, F, F, P, P, F), (0, 0, -5.0, 0, 0, 0)), steps=30)
    assert sim.is_latched()


def test_plug_resting_across_the_slot_does_not_sink() -> None:
    sim = make_sim()
    turn = math.pi / 2  # the 34 mm plug lies across the 16 mm wide slot, on both walls' top faces
    sim.reset((0.0, 0.0, 0.5e-3), (0.0, 0.0, turn))
    deepest = hold(sim, HybridCommand((P, P, F, P, P, P), (0, 0, -10.0, 0, 0, turn)), steps=20)
    assert abs(sim.insertion_depth()) < 0.05e-3
    assert deepest < MAX_PENETRATION
    np.testing.assert_allclose(sim.contact_wrench()[2], 10.0, atol=0.3)


def beside_the_housing(sim) -> None:
    """Teleport the plug to full depth next to the housing, where nothing stops it and no latch is touched."""
    depth = sim.connector.depth
    sim.reset((0.0, 0.035, -depth - 0.2e-3), np.zeros(3))
    assert sim.insertion_depth() >= depth and sim.latches_engaged()  # what v0's check looked at


def test_a_plug_pushed_down_beside_the_housing_is_not_seated() -> None:
    """v0 counted full depth with relaxed latches as success wherever the plug was; PPO found that a
    plug driven around the housing and down beside it 'succeeded'."""
    sim = make_sim()
    beside_the_housing(sim)
    assert not sim.is_seated() and not sim.is_latched()
    sim.close()


def test_v0_check_counts_a_plug_beside_the_housing_as_latched() -> None:
    """``require_in_slot=False`` (the v0 ids) restores v0's check, exploit included."""
    sim = make_sim(require_in_slot=False)
    beside_the_housing(sim)
    assert sim.is_seated() and sim.is_latched()
    sim.close()


def test_v0_check_still_needs_full_depth_and_relaxed_latches() -> None:
    sim = make_sim(require_in_slot=False)
    sim.reset((0.0, 0.0, 0.5e-3))
    hold(sim, HybridCommand((F, F, F, P, P, P), (0, 0, -2.0, 0, 0, 0)), steps=40)
    assert not sim.is_seated() and not sim.is_latched()  # resting on the latch hook, short of full depth
    push_down(sim)
    assert sim.is_latched()
    sim.close()
