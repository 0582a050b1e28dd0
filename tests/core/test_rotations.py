"""Tests for share_rl_envs.core.rotations against analytic rotations."""

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from share_rl_envs.core.rotations import (
    quat_conj,
    quat_from_euler_xyz,
    quat_mul,
    quat_normalize,
    quat_to_mat,
    quat_to_rotvec,
    rotation_error,
    rotvec_to_quat,
)

IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])


def axis_quat(axis: int, angle: float) -> np.ndarray:
    q = np.zeros(4)
    q[0], q[1 + axis] = np.cos(angle / 2), np.sin(angle / 2)
    return q


def axis_mat(axis: int, angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return {
        0: np.array([[1, 0, 0], [0, c, -s], [0, s, c]]),
        1: np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]]),
        2: np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]),
    }[axis]


def rodrigues(rotvec: np.ndarray) -> np.ndarray:
    angle = np.linalg.norm(rotvec)
    k = np.array([[0, -rotvec[2], rotvec[1]], [rotvec[2], 0, -rotvec[0]], [-rotvec[1], rotvec[0], 0]]) / angle
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k


unit_axes = st.tuples(*[st.floats(-1, 1)] * 3).map(np.array).filter(lambda v: np.linalg.norm(v) > 0.1)
unit_axes = unit_axes.map(lambda v: v / np.linalg.norm(v))
rotvecs = st.builds(lambda axis, angle: axis * angle, unit_axes, st.floats(1e-3, np.pi - 1e-6))
quats = st.tuples(*[st.floats(-1, 1)] * 4).map(np.array).filter(lambda q: np.linalg.norm(q) > 0.1)


@given(rotvecs)
def test_rotvec_quat_round_trip(rotvec):
    q = rotvec_to_quat(rotvec)
    assert np.linalg.norm(q) == pytest.approx(1.0, abs=1e-12)
    np.testing.assert_allclose(quat_to_rotvec(q), rotvec, atol=1e-9)
    np.testing.assert_allclose(quat_to_rotvec(-q), rotvec, atol=1e-9)


@given(rotvecs)
def test_quat_to_mat_matches_rodrigues(rotvec):
    np.testing.assert_allclose(quat_to_mat(rotvec_to_quat(rotvec)), rodrigues(rotvec), atol=1e-12)


@given(quats)
def test_quat_to_mat_is_orthonormal(q):
    mat = quat_to_mat(q)  # q is not normalised: quat_to_mat must normalise it
    np.testing.assert_allclose(mat @ mat.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(mat) == pytest.approx(1.0, abs=1e-12)


@pytest.mark.parametrize("axis", [0, 1, 2])
@pytest.mark.parametrize("angle", [0.3, -1.2, 2.5])
def test_quat_to_mat_analytic_axis_rotations(axis, angle):
    np.testing.assert_allclose(quat_to_mat(axis_quat(axis, angle)), axis_mat(axis, angle), atol=1e-15)
    rotvec = np.zeros(3)
    rotvec[axis] = angle
    np.testing.assert_allclose(rotvec_to_quat(rotvec), axis_quat(axis, angle), atol=1e-15)


@given(quats, quats)
def test_quat_mul_composes_matrices(p, q):
    np.testing.assert_allclose(quat_to_mat(quat_mul(p, q)), quat_to_mat(p) @ quat_to_mat(q), atol=1e-12)
    p = quat_normalize(p)
    np.testing.assert_allclose(quat_mul(p, quat_conj(p)), IDENTITY, atol=1e-15)


def test_batched_inputs_match_single():
    rotvecs_ = np.array([[0.1, -0.2, 0.3], [0.0, 0.0, 0.0], [3.0, 0.0, 0.0]])
    q = rotvec_to_quat(rotvecs_)
    assert q.shape == (3, 4)
    for single, row in zip(rotvecs_, q):
        np.testing.assert_array_equal(rotvec_to_quat(single), row)
    np.testing.assert_allclose(quat_to_rotvec(q), rotvecs_, atol=1e-15)
    assert quat_to_mat(q).shape == (3, 3, 3)


def test_zero_rotation_is_exact():
    np.testing.assert_array_equal(rotvec_to_quat(np.zeros(3)), IDENTITY)
    np.testing.assert_array_equal(quat_to_rotvec(IDENTITY), np.zeros(3))
    np.testing.assert_array_equal(rotation_error(axis_quat(1, 0.4), axis_quat(1, 0.4)), np.zeros(3))


def test_rotation_error_about_z_against_identity():
    np.testing.assert_allclose(rotation_error(axis_quat(2, 0.3), IDENTITY), [0, 0, 0.3], atol=1e-15)
    np.testing.assert_allclose(rotation_error(IDENTITY, axis_quat(2, 0.3)), [0, 0, -0.3], atol=1e-15)


def test_rotation_error_is_expressed_in_the_task_frame():
    rz = axis_quat(2, 0.5)
    # target = Rx(0.4) applied after the current Rz(0.5): a task-frame rotation about x
    np.testing.assert_allclose(rotation_error(quat_mul(axis_quat(0, 0.4), rz), rz), [0.4, 0, 0], atol=1e-15)
    # target = Rz(0.5) Rx(0.4): the x rotation happens about the z-rotated x axis
    expected = 0.4 * np.array([np.cos(0.5), np.sin(0.5), 0.0])
    np.testing.assert_allclose(rotation_error(quat_mul(rz, axis_quat(0, 0.4)), rz), expected, atol=1e-15)


def test_rotation_error_takes_the_shortest_path():
    # Rz(3.0) from Rz(-3.0) is +6 rad about z, i.e. 6 - 2pi the short way round
    np.testing.assert_allclose(rotation_error(axis_quat(2, 3.0), axis_quat(2, -3.0)), [0, 0, 6 - 2 * np.pi], atol=1e-12)


@given(quats, quats)
def test_rotation_error_sign_invariant_and_bounded(q_target, q_current):
    error = rotation_error(q_target, q_current)
    assert np.linalg.norm(error) <= np.pi + 1e-12
    assume(np.linalg.norm(error) < np.pi - 1e-6)  # at exactly pi, +error and -error are equally short
    for t, c in [(-q_target, q_current), (q_target, -q_current), (-q_target, -q_current)]:
        np.testing.assert_allclose(rotation_error(t, c), error, atol=1e-12)
    # applying the error to the current orientation reaches the target
    reached = quat_mul(rotvec_to_quat(error), quat_normalize(q_current))
    assert abs(np.dot(reached, quat_normalize(q_target))) == pytest.approx(1.0, abs=1e-12)


def test_small_angle_accuracy():
    np.testing.assert_allclose(rotation_error(axis_quat(0, 1e-9), IDENTITY), [1e-9, 0, 0], rtol=1e-12, atol=0)
    np.testing.assert_allclose(quat_to_rotvec(-axis_quat(2, -1e-9)), [0, 0, -1e-9], rtol=1e-12, atol=0)
    delta = 1e-9 * np.array([0.3, -0.5, 0.8])
    current = rotvec_to_quat([0.7, -1.1, 0.4])
    np.testing.assert_allclose(rotation_error(quat_mul(rotvec_to_quat(delta), current), current), delta, atol=2e-15)


@pytest.mark.parametrize("angles", [[0.2, -0.4, 1.1], [0.0, 0.0, -2.0], [np.pi / 2, 0.3, 0.0]])
def test_quat_from_euler_xyz_is_extrinsic(angles):
    a, b, c = angles
    expected = axis_mat(2, c) @ axis_mat(1, b) @ axis_mat(0, a)
    np.testing.assert_allclose(quat_to_mat(quat_from_euler_xyz(angles)), expected, atol=1e-15)


@pytest.mark.parametrize(
    ("call", "name"),
    [
        (lambda: rotation_error(np.zeros(3), IDENTITY), "q_target"),
        (lambda: rotation_error(IDENTITY, np.zeros(4)), "q_current"),
        (lambda: rotation_error([np.nan, 0, 0, 1], IDENTITY), "q_target"),
        (lambda: rotvec_to_quat([0.0, np.inf, 0.0]), "rotvec"),
        (lambda: rotvec_to_quat(1.0), "rotvec"),
        (lambda: quat_to_rotvec("abcd"), "q"),
        (lambda: quat_normalize(np.zeros(4)), "q"),
        (lambda: quat_mul(IDENTITY, [1.0, 0.0]), "q"),
        (lambda: quat_from_euler_xyz([0.0, 0.0]), "angles"),
    ],
)
def test_invalid_inputs_name_the_argument(call, name):
    with pytest.raises(ValueError, match=rf"^{name} "):
        call()


def test_cross_rows_is_numpys_cross_bit_for_bit():
    from share_rl_envs.core.rotations import cross_rows

    rng = np.random.default_rng(0)
    a, rows, others = rng.normal(size=3), rng.normal(size=(50, 3)), rng.normal(size=(50, 3))
    assert np.array_equal(cross_rows(a, rows), np.cross(a, rows))
    assert np.array_equal(cross_rows(rows, others), np.cross(rows, others))
    assert np.array_equal(cross_rows(np.array([1.0, 0, 0]), np.array([0, 1.0, 0])), [0, 0, 1.0])  # x × y = z
