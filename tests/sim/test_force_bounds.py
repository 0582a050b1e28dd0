"""v2's force model: the F/T stream, speed-limited FORCE axes and bounded velocity leads (share_rl_envs.sim.insertion_sim)."""

from __future__ import annotations

import numpy as np
import pytest

from share_rl_envs.core.controller import HybridCommand
from share_rl_envs.sim.insertion_sim import DEFAULT_FORCE_SPEED_LIMIT, InsertionSim, SimConfig

from .conftest import F, P, V

V1_PHYSICS = {"ft_bandwidth_hz": None, "force_speed_limit": None, "position_speed_limit": None,
              "bounded_velocity_lead": False}
TURN = np.pi / 2  # the plug lies across the slot: the housing's top face is a rigid stop


def impact_peak(**config) -> float:
    """Peak contact force on z of a -50 N FORCE push from 0.5 mm above the rigid stop (adaptive limiter)."""
    sim = InsertionSim(SimConfig(**config))
    sim.reset((0.0, 0.0, 0.5e-3), (0.0, 0.0, TURN))
    command = HybridCommand((P, P, F, P, P, P), (0, 0, -50.0, 0, 0, TURN))
    return max(sim.step(command).max_abs_contact[2] for _ in range(10))


def test_a_force_push_meets_the_housing_gently_in_v2_and_not_in_v1() -> None:
    assert impact_peak() < 30.0  # f_max: measured 12.7 N
    # v1's pure force law, measured with v2's 500 Hz stream (v1's 100 Hz ticks can miss a 2 ms peak)
    assert impact_peak(force_speed_limit=None) > 100.0  # 30 N accelerate the wrist to 120 mm/s


def test_a_force_axis_moves_at_its_speed_limit_in_free_space_and_pushes_with_its_setpoint_in_contact() -> None:
    sim = InsertionSim(SimConfig(limiter="static"))
    sim.reset((0.0, 0.0, 8e-3), (0.0, 0.0, TURN))
    command = HybridCommand((P, P, F, P, P, P), (0, 0, -3.0, 0, 0, TURN))
    sim.step(command)
    assert sim.tcp_twist6()[2] == pytest.approx(-DEFAULT_FORCE_SPEED_LIMIT[2], rel=0.15)  # 11 mm/s: loop overshoot
    for _ in range(15):
        sim.step(command)
    assert sim.contact_wrench()[2] == pytest.approx(3.0, abs=0.05)


def test_a_reversed_velocity_command_acts_at_once_with_a_bounded_lead() -> None:
    """The virtual target leads by at most 2 mm (5 N / 2500 N/m), so a blocked axis pushes with ~5 N."""
    sim = InsertionSim(SimConfig(limiter="static"))
    sim.reset((0.0, 0.0, 1.0e-3), (0.0, 0.0, TURN))
    down = HybridCommand((P, P, V, P, P, P), (0, 0, -0.02, 0, 0, TURN))
    for _ in range(5):
        stats = sim.step(down)
    assert 3.0 < sim.contact_wrench()[2] < 8.0  # lead 2 mm x 2500 N/m + damping 120 N s/m x 20 mm/s
    v1 = InsertionSim(SimConfig(limiter="static", **V1_PHYSICS))
    v1.reset((0.0, 0.0, 1.0e-3), (0.0, 0.0, TURN))
    for _ in range(5):
        v1.step(down)
    assert v1.contact_wrench()[2] > 20.0  # the lead wound up toward the 30 N free-space limit (24.7 N)
    assert stats.max_abs_contact is not None


def test_the_ft_stream_has_every_physics_step_and_reads_the_contact_at_rest() -> None:
    sim = InsertionSim(SimConfig())
    sim.reset((0.0, 0.0, 0.5e-3), (0.0, 0.0, TURN))
    command = HybridCommand((P, P, F, P, P, P), (0, 0, -4.0, 0, 0, TURN))
    for _ in range(20):
        sim.step(command)
    trace = sim.last_ft_trace
    assert trace.contact.shape == trace.reading.shape == trace.limits.shape == (sim.config.substeps, 6)
    np.testing.assert_allclose(trace.reading[-1], trace.contact[-1], atol=0.05)  # settled: filter = input
    np.testing.assert_allclose(sim.measured_wrench(), trace.reading[-1])  # noise off in a bare SimConfig
    np.testing.assert_allclose(sim.contact_wrench(), trace.contact[-1], atol=0.05)


def test_v1_physics_has_no_stream() -> None:
    sim = InsertionSim(SimConfig(**V1_PHYSICS))
    sim.reset((0.0, 0.0, 5e-3))
    stats = sim.step(HybridCommand((P,) * 6, (0, 0, 5e-3, 0, 0, 0)))
    assert sim.last_ft_trace is None
    np.testing.assert_array_equal(stats.max_abs_contact, stats.max_abs_wrench)


@pytest.mark.parametrize("bad", [{"ft_bandwidth_hz": 0.0}, {"force_speed_limit": (0.01,) * 5},
                                 {"force_speed_limit": (0.0,) * 6}, {"position_speed_limit": 0.0},
                                 {"bounded_velocity_lead": "yes"}])
def test_bad_force_model_settings_are_rejected(bad) -> None:
    with pytest.raises(ValueError, match=next(iter(bad))):
        SimConfig(**bad)


def position_impact_peak(**config) -> float:
    """Peak contact force on z of a POSITION target 8 mm below a rigid stop 2 mm away (the collision test)."""
    sim = InsertionSim(SimConfig(**config))
    sim.reset((0.0, 0.0, 2e-3), (0.0, 0.0, TURN))
    command = HybridCommand((P, P, P, P, P, P), (0, 0, -8e-3, 0, 0, TURN))
    return max(sim.step(command).max_abs_contact[2] for _ in range(15))


def test_a_position_move_into_a_stop_is_interpolated_in_v2_and_stepped_in_v1() -> None:
    assert position_impact_peak() < 30.0  # measured 12.5 N: the target moves at 10 mm/s
    assert position_impact_peak(position_speed_limit=None) > 100.0  # 30 N drive the wrist to ~120 mm/s
