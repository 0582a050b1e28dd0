"""InsertionSim API: determinism, save/restore, backends, limiter rates, bad input, rendering."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

from share_rl_envs.core.controller import HybridCommand, RobotState, TaskFrameController
from share_rl_envs.core.sensor import FTSensorNoise
from share_rl_envs.sim.insertion_sim import InsertionSim, SimConfig
from share_rl_envs.sim.scene import SceneConfig

from .conftest import F, P, V, hold, make_sim

SEARCH = HybridCommand((V, V, F, P, P, V), (1e-3, -2e-3, -3.0, 0.0, 0.0, 0.02))


def trajectory(sim: InsertionSim, steps: int = 15) -> np.ndarray:
    rows = []
    for _ in range(steps):
        sim.step(SEARCH)
        rows.append(np.concatenate([sim.tcp_pose6(), sim.measured_wrench(), sim.active_limits]))
    return np.array(rows)


def test_identical_seeds_give_identical_trajectories() -> None:
    config = SimConfig(sensor_noise=FTSensorNoise(enabled=True))
    runs = []
    for _ in range(2):
        sim = InsertionSim(config, seed=3)
        sim.reset((0.4e-3, 0.0, 1e-3), seed=7)
        runs.append(trajectory(sim))
    np.testing.assert_array_equal(runs[0], runs[1])
    other = InsertionSim(config, seed=3)
    other.reset((0.4e-3, 0.0, 1e-3), seed=8)
    assert not np.array_equal(trajectory(other), runs[0]), "the noise seed must matter"


def test_snapshot_restore_reproduces_the_run_bit_for_bit() -> None:
    sim = InsertionSim(SimConfig(sensor_noise=FTSensorNoise(enabled=True)), seed=1)
    sim.reset((0.3e-3, -0.2e-3, 1e-3), seed=2)
    trajectory(sim, 5)
    snap = sim.snapshot()
    first = trajectory(sim)
    sim.restore(snap)
    np.testing.assert_array_equal(trajectory(sim), first)


def test_sim_pickles_and_keeps_running() -> None:
    sim = make_sim()
    sim.reset((0.0, 0.0, 1e-3))
    sim.render(width=32, height=32)
    clone = pickle.loads(pickle.dumps(sim))
    np.testing.assert_array_equal(trajectory(clone, 3), trajectory(sim, 3))


def test_actuator_law_equals_the_pure_controller() -> None:
    """With the limiter wide open, the C-side actuator force is the pure controller's wrench (pure FORCE law, v1)."""
    sim = InsertionSim(SimConfig(limiter="static", limiter_dt=0.002, force_speed_limit=None))
    sim.reset((0.5e-3, -0.3e-3, 8e-3), (0.02, -0.01, 0.03))
    command = HybridCommand((P, F, P, P, P, P), (1e-3, 0.5, 9e-3, 0.0, 0.01, 0.0))
    controller = TaskFrameController(sim.config.gains, sim.config.pose_lower, sim.config.pose_upper)
    for _ in range(3):
        sim.step(command)
        pose, twist = sim.tcp_pose6(), sim.tcp_twist6()
        state = RobotState(position=pose[:3], quat=sim.tcp_quat(), linear_velocity=twist[:3],
                           angular_velocity=twist[3:])
        expected = controller.compute(state, command)
        # Reproduce the actuator force for the current state (ctrl re-linearised as in a tick).
        m, d = sim.model, sim.data
        rot_err = expected[3:]  # rotational POSITION: kp * err - kd * w, compare as a whole below
        force = m.actuator_gainprm[:, 0] * d.ctrl + m.actuator_biasprm[:, 0] + \
            m.actuator_biasprm[:, 1] * d.actuator_length + m.actuator_biasprm[:, 2] * d.actuator_velocity
        # Translational axes are exact; rotational ones were linearised at the last tick (2 ms ago).
        np.testing.assert_allclose(force[:3], expected[:3], rtol=1e-6, atol=1e-6)
        np.testing.assert_allclose(force[3:], rot_err, rtol=0.05, atol=2e-3)


@pytest.mark.parametrize("limiter", ["adaptive", "static", "reference_error"])
def test_actuator_and_python_backends_agree(limiter: str) -> None:
    results = []
    for backend in ("actuator", "python"):
        sim = InsertionSim(SimConfig(backend=backend, limiter=limiter))
        sim.reset((0.3e-3, 0.0, 1e-3))
        # Compliant x, y from a 0.3 mm offset; a 3 N push slides in and stalls on the latch hook.
        hold(sim, HybridCommand((F, F, F, P, P, P), (0, 0, -3.0, 0, 0, 0)), steps=30)
        results.append((sim.insertion_depth(), sim.contact_wrench()[2], sim.tcp_pose6()[:2]))
    (d_a, f_a, xy_a), (d_p, f_p, xy_p) = results
    assert d_a == pytest.approx(d_p, abs=0.3e-3)
    assert f_a == pytest.approx(f_p, abs=0.2)
    assert f_a == pytest.approx(3.0, abs=0.2)
    np.testing.assert_allclose(xy_a, xy_p, atol=0.2e-3)


def pressing_force(limiter_dt: float, seed: int) -> np.ndarray:
    """Fz readings (10 Hz) while the adaptive limiter holds a 20 N push on a rigid stop."""
    sim = InsertionSim(SimConfig(limiter_dt=limiter_dt, sensor_noise=FTSensorNoise(enabled=True)), seed=seed)
    turn = np.pi / 2  # across the slot, on the housing's top face
    sim.reset((0.0, 0.0, 0.5e-3), (0.0, 0.0, turn))
    push = HybridCommand((P, P, F, P, P, P), (0, 0, -20.0, 0, 0, turn))
    hold(sim, push, steps=10)  # settle 1 s
    readings = []
    for _ in range(10):
        sim.step(push)
        # The limiter regulates the *reading*: true force + this episode's sensor bias.
        readings.append(sim.contact_wrench()[2] + sim.sensor.bias[2])
    return np.array(readings)


def test_limiter_at_100hz_matches_500hz_reference_statistics() -> None:
    fast = np.concatenate([pressing_force(0.002, s) for s in range(3)])
    slow = np.concatenate([pressing_force(0.01, s) for s in range(3)])
    # Both hold the adaptive fixed point F* = 5 N (the paper's contact limit) ...
    assert fast.mean() == pytest.approx(5.0, abs=0.3)
    assert slow.mean() == pytest.approx(fast.mean(), abs=0.15)
    # ... with the same spread (sensor noise passes through the limit).
    assert slow.std() == pytest.approx(fast.std(), abs=0.3)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"backend": "gpu"}, "backend"),
        ({"limiter": "soft"}, "limiter"),
        ({"limiter_dt": 0.003}, "limiter_dt"),
        ({"limiter_dt": 0.02, "ctrl_dt": 0.1}, "limiter_dt"),
        ({"ctrl_dt": 0.0}, "ctrl_dt"),
        ({"force_lag_tau": -1.0}, "force_lag_tau"),
        ({"force_lag_tau": 0.1}, "backend='python'"),
        ({"pose_lower": (0,) * 6, "pose_upper": (0,) * 6}, "pose_lower"),
        ({"require_in_slot": "no"}, "require_in_slot"),
    ],
)
def test_bad_config_is_rejected_with_the_parameter_name(kwargs, message) -> None:
    with pytest.raises(ValueError, match=message):
        SimConfig(**kwargs)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"connector": "hanq"}, "valid choices"),
        ({"clearance": 0.0}, "clearance"),
        ({"clearance": 2e-3}, "clearance"),
        ({"chamfer": -1e-3}, "chamfer"),
    ],
)
def test_bad_scene_is_rejected(kwargs, message) -> None:
    with pytest.raises(ValueError, match=message):
        SceneConfig(**kwargs)


def test_bad_commands_and_poses_are_rejected() -> None:
    sim = make_sim()
    with pytest.raises(ValueError, match="setpoint"):
        HybridCommand((P,) * 6, (0, 0, np.nan, 0, 0, 0))
    with pytest.raises(TypeError, match="HybridCommand"):
        sim.step([0, 0, 0, 0, 0, 0])
    with pytest.raises(ValueError, match="tcp_position"):
        sim.reset((0.0, np.inf, 0.0))


def test_wrist_camera_renders_the_slot() -> None:
    sim = make_sim()
    sim.reset((0.0, 0.0, 10e-3))
    image = sim.render("wrist_cam", 128, 128)
    assert image.shape == (128, 128, 3) and image.dtype == np.uint8
    assert image.std() > 10, "a blank frame: the camera sees nothing"
    sim.reset((3e-3, 0.0, 10e-3))
    assert np.abs(sim.render("wrist_cam", 128, 128).astype(int) - image).mean() > 1, "the view must follow the wrist"
    sim.close()
