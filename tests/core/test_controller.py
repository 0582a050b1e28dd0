"""Tests for share_rl_envs.core.controller: hand-computed laws, bounds, lag, Jacobians, validation."""

import dataclasses

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from share_rl_envs.core.controller import (
    AxisMode,
    ControllerGains,
    FirstOrderLag,
    HybridCommand,
    RobotState,
    TaskFrameController,
    apply_pose_bounds,
    critical_damping,
    impedance_wrench,
    pose_error,
    speed_limited_force,
)
from share_rl_envs.core.rotations import quat_from_euler_xyz, quat_mul, rotation_error, rotvec_to_quat

P, V, F = AxisMode.POSITION, AxisMode.VELOCITY, AxisMode.FORCE
IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])
GAINS = ControllerGains.default()  # kp 2500/20, kd 120/1.0, kd_force 250/0.5


def test_defaults_and_critical_damping():
    np.testing.assert_array_equal(GAINS.kp, [2500, 2500, 2500, 20, 20, 20])
    np.testing.assert_array_equal(GAINS.kd, [120, 120, 120, 1, 1, 1])
    np.testing.assert_array_equal(GAINS.kd_force, [250, 250, 250, 0.5, 0.5, 0.5])
    assert critical_damping(2500.0, 2.0) == pytest.approx(2 * np.sqrt(5000))
    damping = critical_damping(GAINS.kp, [2, 2, 2, 0.01, 0.01, 0.01])
    np.testing.assert_allclose(damping[[0, 3]], [141.42, 0.8944], rtol=1e-4)
    with pytest.raises(ValueError, match="mass"):
        critical_damping(1.0, 0.0)


def test_mixed_mode_laws_against_hand_computation():
    state = RobotState(
        position=[0.015, 0.0, 0.03],
        quat=IDENTITY,
        linear_velocity=[0.1, 0.02, -0.01],
        angular_velocity=[0.3, -0.2, 0.4],
    )
    command = HybridCommand([P, V, F, P, P, V], setpoint=[0.02, 0.01, -2.0, 0.01, 0.0, 0.5])
    expected = [
        2500 * (0.02 - 0.015) - 120 * 0.1,  # x POSITION:  0.5
        120 * (0.01 - 0.02),  # y VELOCITY: -1.2
        -2.0 - 250 * -0.01,  # z FORCE:    0.5
        20 * 0.01 - 1.0 * 0.3,  # a POSITION: -0.1
        20 * 0.0 - 1.0 * -0.2,  # b POSITION:  0.2
        1.0 * (0.5 - 0.4),  # c VELOCITY:  0.1
    ]
    np.testing.assert_allclose(impedance_wrench(state, command, GAINS), expected, atol=1e-12)
    np.testing.assert_allclose(pose_error(state, command), [0.005, 0, 0, 0.01, 0, 0], atol=1e-15)


def test_non_position_rotational_setpoints_do_not_leak_into_the_orientation_target():
    state = RobotState(position=np.zeros(3), quat=rotvec_to_quat([0.1, -0.05, 0.4]))
    errors = [pose_error(state, HybridCommand([V, V, F, P, P, V], [0, 0, 5, 0, 0, c])) for c in (0.5, -3.0)]
    np.testing.assert_array_equal(errors[0], errors[1])
    expected = rotation_error(rotvec_to_quat([0.0, 0.0, 0.4]), state.quat)
    np.testing.assert_allclose(errors[0], [0, 0, 0, *expected[:2], 0], atol=1e-15)


def test_target_quat_overrides_rotational_setpoints():
    state = RobotState(position=np.zeros(3), quat=IDENTITY)
    target = quat_from_euler_xyz([0.0, 0.0, 0.3])
    command = HybridCommand([P] * 6, np.array([0, 0, 0, 1.0, 1.0, 1.0]), target_quat=2 * target)
    np.testing.assert_allclose(pose_error(state, command), [0, 0, 0, 0, 0, 0.3], atol=1e-15)


@given(
    st.lists(st.sampled_from(AxisMode), min_size=6, max_size=6),
    st.lists(st.floats(-1, 1), min_size=21, max_size=21),
)
def test_mixed_modes_match_uniform_mode_laws_per_axis(modes, values):
    v = np.array(values)
    state = RobotState(v[:3], rotvec_to_quat(v[3:6]), v[6:9], v[9:12], v[12:18])
    target = rotvec_to_quat(v[18:21])
    wrench = impedance_wrench(state, HybridCommand(modes, v[12:18], target), GAINS)
    for i, mode in enumerate(modes):
        uniform = impedance_wrench(state, HybridCommand([mode] * 6, v[12:18], target), GAINS)
        assert wrench[i] == uniform[i]


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_error_clip_caps_the_stiffness_term(sign):
    state = RobotState(position=np.zeros(3), quat=IDENTITY)
    command = HybridCommand([P, P, V, P, P, P], sign * np.array([0.1, 0.001, 0.05, 0.5, 0.0, 0.0]))
    clip = np.array([0.002, 0.002, 0.002, 0.05, np.inf, np.inf])
    wrench = impedance_wrench(state, command, GAINS, error_clip=clip)
    # x clipped to 2 mm, y (1 mm) below the clip, z is a VELOCITY axis (clip does not apply)
    np.testing.assert_allclose(wrench, sign * np.array([5.0, 2.5, 6.0, 1.0, 0.0, 0.0]), atol=1e-12)
    scalar_clipped = impedance_wrench(state, command, GAINS, error_clip=0.002)
    np.testing.assert_allclose(scalar_clipped[:2], sign * np.array([5.0, 2.5]))
    with pytest.raises(ValueError, match="error_clip"):
        impedance_wrench(state, command, GAINS, error_clip=-1.0)


@pytest.mark.parametrize(
    ("pose", "wrench", "expected"),
    [
        (0.05, 3.0, 3.0),  # inside
        (0.05, -3.0, -3.0),
        (0.12, 3.0, 0.0),  # above upper, pushing further up
        (0.12, -3.0, -3.0),  # above upper, pushing back in
        (-0.12, -3.0, 0.0),  # below lower, pushing further down
        (-0.12, 3.0, 3.0),
        (0.1, 3.0, 3.0),  # on the bound counts as inside
    ],
)
def test_pose_bounds(pose, wrench, expected):
    lower, upper = np.full(6, -0.1), np.full(6, 0.1)
    out = apply_pose_bounds(np.full(6, wrench), np.full(6, pose), lower, upper)
    np.testing.assert_array_equal(out, np.full(6, expected))


def test_pose_bounds_per_axis_and_validation():
    lower = np.array([-0.1, -0.1, 0.0, -np.inf, -0.2, -0.2])
    upper = np.array([0.1, 0.1, 0.05, np.inf, 0.2, 0.2])
    pose = np.array([0.2, 0.0, -0.01, 100.0, 0.3, 0.0])
    wrench = np.array([1.0, 1.0, -1.0, 1.0, -1.0, 1.0])
    np.testing.assert_array_equal(apply_pose_bounds(wrench, pose, lower, upper), [0, 1, 0, 1, -1, 1])
    with pytest.raises(ValueError, match=r"lower\[2\] \(axis z\)"):
        apply_pose_bounds(wrench, pose, lower, np.where(np.arange(6) == 2, -1.0, upper))
    with pytest.raises(ValueError, match="upper"):
        apply_pose_bounds(wrench, pose, lower, upper[:5])


def test_task_frame_controller_applies_bounds_after_the_law():
    lower, upper = np.array([-0.05, -0.05, 0.0, -0.5, -0.5, -0.5]), np.array([0.05, 0.05, 0.04, 0.5, 0.5, 0.5])
    controller = TaskFrameController(GAINS, lower, upper)
    state = RobotState(position=[0.06, 0.0, 0.045], quat=IDENTITY)
    command = HybridCommand([P, P, V, P, P, P], [0.1, -0.01, 0.02, 0, 0, 0])
    unbounded = impedance_wrench(state, command, GAINS)
    np.testing.assert_allclose(unbounded[:3], [100.0, -25.0, 2.4])
    np.testing.assert_allclose(controller.compute(state, command), [0.0, -25.0, 0.0, 0, 0, 0])
    np.testing.assert_allclose(controller.compute(state, command, error_clip=0.002)[1], -5.0)
    with pytest.raises(ValueError, match="lower_bounds"):
        TaskFrameController(GAINS, upper, lower)
    with pytest.raises(TypeError, match="gains"):
        TaskFrameController({"kp": 1}, lower, upper)


@pytest.mark.parametrize("use_target_quat", [True, False])
@pytest.mark.parametrize("offset", [0.0, 1e-4])
def test_position_law_jacobian_is_minus_kp(use_target_quat, offset):
    target_pos, target_rotvec = np.array([0.01, -0.02, 0.03]), np.array([0.4, -0.3, 1.2])
    target = rotvec_to_quat(target_rotvec)
    command = HybridCommand([P] * 6, np.r_[target_pos, target_rotvec], target if use_target_quat else None)
    base = offset * np.array([1.0, -2.0, 0.5, -1.0, 0.7, 2.0])

    def wrench(x):
        quat = quat_mul(rotvec_to_quat(x[3:]), target)  # task-frame rotation of the target orientation
        return impedance_wrench(RobotState(target_pos + x[:3], quat), command, GAINS)

    h = 1e-6
    jacobian = np.column_stack([(wrench(base + h * e) - wrench(base - h * e)) / (2 * h) for e in np.eye(6)])
    np.testing.assert_allclose(jacobian, -np.diag(GAINS.kp), atol=GAINS.kp.max() * (1e-7 + 4 * offset))
    error_jacobian = jacobian[3:, 3:] / GAINS.kp[3]
    np.testing.assert_allclose(error_jacobian, -np.eye(3), atol=1e-6 + 4 * offset)


def test_first_order_lag_step_response():
    tau, dt = 0.05, 0.002
    lag = FirstOrderLag(tau, dt)
    t = dt * np.arange(1, 201)
    response = np.array([lag(1.0) for _ in t])
    np.testing.assert_allclose(response, 1 - np.exp(-t / tau), rtol=0, atol=1e-12)
    lag.reset([2.0, -4.0])
    np.testing.assert_allclose(lag([0.0, 0.0]), np.exp(-dt / tau) * np.array([2.0, -4.0]))
    lag.reset()
    assert lag.value is None
    np.testing.assert_allclose(lag(np.ones(6)), np.full(6, 1 - np.exp(-dt / tau)))
    with pytest.raises(ValueError, match="x must have shape"):
        lag(np.ones(3))


def test_first_order_lag_zero_tau_passes_through_and_validates():
    lag = FirstOrderLag(0.0, 0.002)
    x = np.array([0.1, -3.0, 7.0])
    np.testing.assert_array_equal(lag(x), x)
    np.testing.assert_array_equal(lag(-x), -x)
    for tau, dt, name in [(-0.1, 0.002, "tau"), (np.nan, 0.002, "tau"), (0.1, 0.0, "dt")]:
        with pytest.raises(ValueError, match=name):
            FirstOrderLag(tau, dt)
    with pytest.raises(ValueError, match="x must be finite"):
        lag([np.nan, 0.0, 0.0])


@pytest.mark.parametrize(("axis", "name"), [(0, "x"), (2, "z"), (4, "b")])
def test_nan_setpoint_names_the_axis(axis, name):
    setpoint = np.zeros(6)
    setpoint[axis] = np.nan
    with pytest.raises(ValueError, match=rf"setpoint\[{axis}\] \(axis {name}\)"):
        HybridCommand([P] * 6, setpoint)


def test_command_validation():
    with pytest.raises(ValueError, match="modes must have 6"):
        HybridCommand([P] * 5, np.zeros(6))
    with pytest.raises(ValueError, match=r"modes\[3\] \(axis a\)"):
        HybridCommand([P, P, P, 7, P, P], np.zeros(6))
    with pytest.raises(ValueError, match="setpoint must have shape"):
        HybridCommand([P] * 6, np.zeros(3))
    with pytest.raises(ValueError, match="target_quat"):
        HybridCommand([P] * 6, np.zeros(6), target_quat=np.zeros(4))
    command = HybridCommand([0, 1, 2, 0, 1, 2], np.zeros(6))
    assert command.modes == (P, V, F, P, V, F)
    with pytest.raises(ValueError):
        command.setpoint[0] = 1.0  # read-only


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"kp": -np.ones(6)}, "kp"),
        ({"kd": np.ones(5)}, "kd"),
        ({"kd_force": np.r_[np.ones(5), np.nan]}, r"kd_force\[5\]"),
        ({"kd": np.r_[np.ones(5), np.inf]}, r"kd\[5\]"),
    ],
)
def test_bad_gains_name_the_field(kwargs, name):
    fields = {"kp": np.ones(6), "kd": np.ones(6), "kd_force": np.ones(6), **kwargs}
    with pytest.raises(ValueError, match=rf"^{name}"):
        ControllerGains(**fields)


def test_gains_are_immutable():
    with pytest.raises(dataclasses.FrozenInstanceError):
        GAINS.kp = np.zeros(6)
    with pytest.raises(ValueError):
        GAINS.kp[0] = 0.0


def test_robot_state_vectors_and_validation():
    quat = rotvec_to_quat([0.0, 0.2, 0.0])
    state = RobotState([1, 2, 3], 3 * quat, [4, 5, 6], [7, 8, 9], np.zeros(6))
    np.testing.assert_allclose(state.quat, quat)
    np.testing.assert_allclose(state.pose6, [1, 2, 3, 0, 0.2, 0], atol=1e-15)
    np.testing.assert_array_equal(state.twist6, [4, 5, 6, 7, 8, 9])
    with pytest.raises(ValueError, match="quat"):
        RobotState(np.zeros(3), np.zeros(4))
    with pytest.raises(ValueError, match=r"angular_velocity\[1\]"):
        RobotState(np.zeros(3), IDENTITY, angular_velocity=[0, np.nan, 0])


# --------------------------------------------------------------------------- speed-limited FORCE axes


def test_speed_limited_force_moves_at_the_limit_toward_the_force_and_bounds_the_push() -> None:
    P, V, F = AxisMode.POSITION, AxisMode.VELOCITY, AxisMode.FORCE
    command = HybridCommand((V, F, F, P, P, F), (0.01, 3.0, -2.0, 0.1, 0.0, 0.0))
    limit = (0.01, 0.02, 0.03, 0.1, 0.2, 0.3)
    converted, lower, upper = speed_limited_force(command, limit)
    assert converted.modes == (V, V, V, P, P, F)  # a zero-force axis stays a (damped, compliant) FORCE axis
    np.testing.assert_allclose(converted.setpoint, (0.01, 0.02, -0.03, 0.1, 0.0, 0.0))
    np.testing.assert_array_equal(lower, (-np.inf, -np.inf, -2.0, -np.inf, -np.inf, -np.inf))
    np.testing.assert_array_equal(upper, (np.inf, 3.0, np.inf, np.inf, np.inf, np.inf))
    with pytest.raises(ValueError, match="speed_limit must be >= 0"):
        speed_limited_force(command, (-1.0,) * 6)


def test_position_reference_moves_at_the_speed_limit_and_then_holds_the_setpoint() -> None:
    from share_rl_envs.core.controller import PositionReference

    P, V = AxisMode.POSITION, AxisMode.VELOCITY
    ref = PositionReference()
    speed = [0.01, 0.01, 0.01, float("inf"), float("inf"), float("inf")]
    modes, setpoint = (P, P, V, P, P, P), [0.003, -0.001, 0.5, 0.2, 0.0, 0.0]
    pose = [0.0] * 6
    out = ref.update(pose, modes, setpoint, 0.1, speed)
    assert out[0] == pytest.approx(0.001) and out[1] == pytest.approx(-0.001)  # 1 mm per 0.1 s; y arrives
    assert out[2] == 0.5 and out[3] == 0.2  # VELOCITY and unlimited axes pass their setpoint
    for _ in range(3):
        out = ref.update(pose, modes, setpoint, 0.1, speed)
    assert out[0] == pytest.approx(0.003) and ref.active  # arrived; holds the setpoint from now on
    out = ref.update(pose, (V,) * 6, setpoint, 0.1, speed)
    assert not ref.active  # left POSITION mode: the next entry starts from the pose again
