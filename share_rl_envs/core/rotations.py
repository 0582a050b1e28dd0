"""Quaternion and rotation-vector maths in pure NumPy.

Conventions:

* quaternions are ``[w, x, y, z]`` (scalar first, as in MuJoCo), composed with the
  Hamilton product and acting as active rotations: ``quat_mul(p, q)`` applies ``q``
  first, then ``p``;
* rotation vectors are ``axis * angle`` with the angle in ``[0, pi]`` (shortest path);
* every function takes one value (shape ``(4,)`` / ``(3,)``) or a stack of them
  (shape ``(..., 4)`` / ``(..., 3)``) and broadcasts over the leading dimensions.

Invalid inputs (wrong trailing size, non-finite entries, zero-norm quaternions) raise
``ValueError`` naming the offending argument.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

_MIN_QUAT_NORM = 1e-12
_CONJ_SIGNS = np.array([1.0, -1.0, -1.0, -1.0])


def _as_array(value: npt.ArrayLike, name: str, size: int) -> np.ndarray:
    """Return ``value`` as a float array of shape ``(..., size)`` with finite entries."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be numeric, got {value!r}") from exc
    if arr.ndim == 0 or arr.shape[-1] != size:
        raise ValueError(f"{name} must have shape (..., {size}), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {arr}")
    return arr


def _as_unit_quat(value: npt.ArrayLike, name: str) -> np.ndarray:
    """Validate a quaternion (stack) and scale it to unit norm."""
    q = _as_array(value, name, 4)
    norm = np.linalg.norm(q, axis=-1, keepdims=True)
    if np.any(norm < _MIN_QUAT_NORM):
        raise ValueError(f"{name} must have non-zero norm, got {q}")
    return q / norm


def quat_normalize(q: npt.ArrayLike) -> np.ndarray:
    """Scale a quaternion to unit norm.

    :param q: quaternion(s) ``[w, x, y, z]``, shape ``(..., 4)``, non-zero norm.
    :returns: unit quaternion(s) of the same shape.
    """
    return _as_unit_quat(q, "q")


def quat_conj(q: npt.ArrayLike) -> np.ndarray:
    """Quaternion conjugate ``[w, -x, -y, -z]`` (the inverse of a unit quaternion).

    :param q: quaternion(s), shape ``(..., 4)``.
    :returns: conjugate(s), same shape.
    """
    return _as_array(q, "q", 4) * _CONJ_SIGNS


def quat_mul(p: npt.ArrayLike, q: npt.ArrayLike) -> np.ndarray:
    """Hamilton product ``p ⊗ q`` (rotation ``q`` followed by ``p``).

    :param p: left quaternion(s), shape ``(..., 4)``.
    :param q: right quaternion(s), shape ``(..., 4)``, broadcastable with ``p``.
    :returns: product(s), shape ``(..., 4)``.
    """
    p, q = _as_array(p, "p", 4), _as_array(q, "q", 4)
    pw, px, py, pz = np.moveaxis(p, -1, 0)
    qw, qx, qy, qz = np.moveaxis(q, -1, 0)
    # [pw qw - pv.qv, pw qv + qw pv + pv x qv], written out (np.cross is slow for small arrays)
    return np.stack(
        [
            pw * qw - px * qx - py * qy - pz * qz,
            pw * qx + px * qw + py * qz - pz * qy,
            pw * qy - px * qz + py * qw + pz * qx,
            pw * qz + px * qy - py * qx + pz * qw,
        ],
        axis=-1,
    )


def quat_to_rotvec(q: npt.ArrayLike) -> np.ndarray:
    """Rotation vector (axis * angle, angle in ``[0, pi]``) of a quaternion.

    ``q`` and ``-q`` give the same result; the computation stays accurate for tiny angles.

    :param q: quaternion(s), shape ``(..., 4)``, any non-zero norm.
    :returns: rotation vector(s), shape ``(..., 3)``.
    """
    q = _as_unit_quat(q, "q")
    q = np.where(q[..., :1] < 0.0, -q, q)  # w >= 0 selects the shortest path
    w, v = q[..., :1], q[..., 1:]
    s = np.linalg.norm(v, axis=-1, keepdims=True)  # sin(angle / 2)
    # angle / s = 2 atan2(s, w) / s, whose limit for s -> 0 (w -> 1) is 2.
    scale = np.where(s > 0.0, 2.0 * np.arctan2(s, w) / np.where(s > 0.0, s, 1.0), 2.0)
    return scale * v


def rotvec_to_quat(rotvec: npt.ArrayLike) -> np.ndarray:
    """Unit quaternion of a rotation vector.

    :param rotvec: rotation vector(s) (axis * angle, radians), shape ``(..., 3)``.
    :returns: unit quaternion(s) ``[w, x, y, z]``, shape ``(..., 4)``.
    """
    r = _as_array(rotvec, "rotvec", 3)
    angle = np.linalg.norm(r, axis=-1, keepdims=True)
    # sin(angle / 2) / angle = sinc(angle / 2pi) / 2 with NumPy's normalised sinc; exact at 0.
    return np.concatenate([np.cos(angle / 2.0), 0.5 * np.sinc(angle / (2.0 * np.pi)) * r], axis=-1)


def quat_to_mat(q: npt.ArrayLike) -> np.ndarray:
    """Rotation matrix of a quaternion.

    :param q: quaternion(s), shape ``(..., 4)``, any non-zero norm.
    :returns: rotation matrix (matrices), shape ``(..., 3, 3)``.
    """
    q = _as_unit_quat(q, "q")
    w, x, y, z = np.moveaxis(q, -1, 0)
    entries = [
        1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
        2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
        2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y),
    ]
    return np.stack(entries, axis=-1).reshape(q.shape[:-1] + (3, 3))


def quat_from_euler_xyz(angles: npt.ArrayLike) -> np.ndarray:
    """Quaternion of extrinsic x-y-z Euler angles (the paper's a, b, c).

    Rotates about the fixed x axis by ``a``, then the fixed y axis by ``b``, then the
    fixed z axis by ``c``: ``R = Rz(c) @ Ry(b) @ Rx(a)``.

    :param angles: ``[a, b, c]`` in radians, shape ``(..., 3)``.
    :returns: unit quaternion(s), shape ``(..., 4)``.
    """
    e = _as_array(angles, "angles", 3)
    qx, qy, qz = (rotvec_to_quat(e[..., i : i + 1] * np.eye(3)[i]) for i in range(3))
    return quat_mul(qz, quat_mul(qy, qx))


def rotation_error(q_target: npt.ArrayLike, q_current: npt.ArrayLike) -> np.ndarray:
    """Rotation vector of ``q_target ⊗ q_current^-1``, expressed in the world/task frame.

    This is the rotation that carries the current orientation onto the target, so a
    small world-frame rotation ``delta`` applied to the current orientation changes the
    error by ``-delta``. Shortest path; invariant to the sign of either quaternion.

    :param q_target: target orientation(s), shape ``(..., 4)``.
    :param q_current: current orientation(s), shape ``(..., 4)``.
    :returns: rotation vector(s), shape ``(..., 3)``, norm in ``[0, pi]``.
    """
    q_target = _as_unit_quat(q_target, "q_target")
    q_current = _as_unit_quat(q_current, "q_current")
    return quat_to_rotvec(quat_mul(q_target, q_current * _CONJ_SIGNS))


def cross_rows(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``np.cross(a, b)`` over the last axis (length 3), broadcasting, with the same arithmetic (equal bits).

    ``np.cross`` spends ~20-30 us per call on moving axes; this is ~10 us on the F/T trace's (50, 3) arrays,
    twice per control step.
    """
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)
