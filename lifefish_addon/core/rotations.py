"""Rotations as numpy arrays: quaternions, matrices, Euler angles, rig axes.

Quaternions are (w, x, y, z) in the last axis, shape (..., 4); matrices are
(..., 3, 3) and act on column vectors. Every function is vectorised over the
leading axes. Functions that work "along time" take the time axis to be the
one just before the components: (..., T, 4) or (..., T, 3).

Euler angles follow Blender's convention exactly: the order 'XYZ' applies X
first, then Y, then Z, so the matrix is Rz @ Ry @ Rx; the angles are always
stored as (x, y, z) whatever the order.
"""

from __future__ import annotations

import numpy as np

EULER_ORDERS = ("XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX")
"""Blender's six Euler rotation orders."""

AXES = ("X", "-X", "Y", "-Y", "Z", "-Z")
"""Signed axis names accepted by :func:`axis_vector` and :func:`axis_basis`."""

_AXIS_INDEX = {"X": 0, "Y": 1, "Z": 2}
_GIMBAL_EPSILON = 16 * np.finfo(np.float32).eps


def quaternion_multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The Hamilton product a * b (apply b first, then a), shape (..., 4)."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    aw, ax, ay, az = a[..., 0], a[..., 1], a[..., 2], a[..., 3]
    bw, bx, by, bz = b[..., 0], b[..., 1], b[..., 2], b[..., 3]
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[..., 0] = aw * bw - ax * bx - ay * by - az * bz
    out[..., 1] = aw * bx + ax * bw + ay * bz - az * by
    out[..., 2] = aw * by - ax * bz + ay * bw + az * bx
    out[..., 3] = aw * bz + ax * by - ay * bx + az * bw
    return out


def quaternion_conjugate(q: np.ndarray) -> np.ndarray:
    """(w, -x, -y, -z): the inverse of a unit quaternion."""
    q = np.asarray(q, dtype=float)
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def quaternion_normalize(q: np.ndarray) -> np.ndarray:
    """Scale each quaternion to unit length."""
    q = np.asarray(q, dtype=float)
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def quaternion_to_matrix(q: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) of quaternions (..., 4), normalised first."""
    q = np.asarray(q, dtype=float)
    w, x, y, z = (q[..., n] for n in range(4))
    scale = 2.0 / np.sum(q * q, axis=-1)
    xs, ys, zs = x * scale, y * scale, z * scale
    wx, wy, wz = w * xs, w * ys, w * zs
    xx, xy, xz = x * xs, x * ys, x * zs
    yy, yz, zz = y * ys, y * zs, z * zs
    m = np.empty(q.shape[:-1] + (3, 3))
    m[..., 0, 0] = 1.0 - (yy + zz)
    m[..., 0, 1] = xy - wz
    m[..., 0, 2] = xz + wy
    m[..., 1, 0] = xy + wz
    m[..., 1, 1] = 1.0 - (xx + zz)
    m[..., 1, 2] = yz - wx
    m[..., 2, 0] = xz - wy
    m[..., 2, 1] = yz + wx
    m[..., 2, 2] = 1.0 - (xx + yy)
    return m


def matrix_to_quaternion(matrix: np.ndarray) -> np.ndarray:
    """Unit quaternions (..., 4) with w >= 0 of rotation matrices (..., 3, 3).

    Uses the largest of the four diagonal combinations for each matrix, so
    it is accurate for every rotation, including half turns.
    """
    m = np.asarray(matrix, dtype=float)
    m00, m11, m22 = m[..., 0, 0], m[..., 1, 1], m[..., 2, 2]
    candidates = np.stack((
        np.stack((1 + m00 + m11 + m22, m[..., 2, 1] - m[..., 1, 2],
                  m[..., 0, 2] - m[..., 2, 0], m[..., 1, 0] - m[..., 0, 1]), -1),
        np.stack((m[..., 2, 1] - m[..., 1, 2], 1 + m00 - m11 - m22,
                  m[..., 0, 1] + m[..., 1, 0], m[..., 0, 2] + m[..., 2, 0]), -1),
        np.stack((m[..., 0, 2] - m[..., 2, 0], m[..., 0, 1] + m[..., 1, 0],
                  1 - m00 + m11 - m22, m[..., 1, 2] + m[..., 2, 1]), -1),
        np.stack((m[..., 1, 0] - m[..., 0, 1], m[..., 0, 2] + m[..., 2, 0],
                  m[..., 1, 2] + m[..., 2, 1], 1 - m00 - m11 + m22), -1),
    ), axis=-2)
    traces = np.stack((1 + m00 + m11 + m22, 1 + m00 - m11 - m22,
                       1 - m00 + m11 - m22, 1 - m00 - m11 + m22), -1)
    best = np.argmax(traces, axis=-1)
    q = np.take_along_axis(candidates, best[..., None, None], axis=-2)[..., 0, :]
    q = quaternion_normalize(q)
    return np.where(q[..., :1] < 0, -q, q)


def quaternion_from_axis_angle(axis: np.ndarray, angle_rad: np.ndarray) -> np.ndarray:
    """Quaternions rotating by ``angle_rad`` (...) about unit ``axis`` (3,) or (..., 3)."""
    half = 0.5 * np.asarray(angle_rad, dtype=float)
    axis = np.asarray(axis, dtype=float)
    axis = axis / np.linalg.norm(axis, axis=-1, keepdims=True)
    return np.concatenate((np.cos(half)[..., None],
                           np.sin(half)[..., None] * axis), axis=-1)


def quaternion_to_axis_angle(q: np.ndarray) -> np.ndarray:
    """(angle, x, y, z) per quaternion (..., 4), Blender's axis-angle layout.

    The angle is in [0, 2 pi]; a zero rotation gets the axis +Y, as in
    Blender.
    """
    q = quaternion_normalize(q)
    vector = q[..., 1:]
    length = np.linalg.norm(vector, axis=-1)
    angle = 2.0 * np.arctan2(length, q[..., 0])
    safe = np.where(length > 0, length, 1.0)[..., None]
    axis = np.where(length[..., None] > 0, vector / safe, np.array([0.0, 1.0, 0.0]))
    return np.concatenate((angle[..., None], axis), axis=-1)


def quaternion_continuity(q: np.ndarray, reference: np.ndarray | None = None) -> np.ndarray:
    """Flip signs along time (axis -2) so consecutive quaternions have dot >= 0.

    ``reference`` (..., 4), if given, picks the sign of the first sample:
    the one closer to it (for example the object's current rotation).
    """
    q = np.asarray(q, dtype=float)
    dots = np.sum(q[..., 1:, :] * q[..., :-1, :], axis=-1)
    steps = np.where(dots < 0, -1.0, 1.0)
    first = np.ones(q.shape[:-2] + (1,))
    if reference is not None:
        first = np.where(np.sum(q[..., :1, :] * np.asarray(reference, float)[..., None, :],
                                axis=-1) < 0, -1.0, 1.0)
    signs = np.cumprod(np.concatenate((first, steps), axis=-1), axis=-1)
    return q * signs[..., None]


def _euler_axes(order: str) -> tuple[int, int, int, float]:
    """Axis indices (first, second, third applied) and the parity sign."""
    if order not in EULER_ORDERS:
        raise ValueError(f"Euler order must be one of {', '.join(EULER_ORDERS)}, "
                         f"got {order!r}")
    i, j, k = (_AXIS_INDEX[letter] for letter in order)
    parity = 1.0 if (j - i) % 3 == 1 else -1.0
    return i, j, k, parity


def _euler_first(element, order: str) -> tuple[np.ndarray, np.ndarray]:
    """The first Euler solution (..., 3), as (x, y, z), of the rotation whose
    matrix entries ``element(row, column)`` gives, and where it is at the
    gimbal pole (...).

    With (a, b, c) the angles about the first, second and third axis
    applied, this solution has b in [-pi/2, pi/2]; at the pole (cos b ~ 0)
    c is 0.
    """
    i, j, k, s = _euler_axes(order)
    m_ii = element(i, i)
    cos_b = np.hypot(m_ii, element(j, i))
    pole = cos_b <= _GIMBAL_EPSILON
    first = np.empty(cos_b.shape + (3,))
    first[..., i] = np.arctan2(s * element(k, j), element(k, k))
    first[..., j] = np.arctan2(-s * element(k, i), cos_b)
    first[..., k] = np.arctan2(s * element(j, i), m_ii)
    if np.any(pole):
        first[..., i][pole] = np.arctan2(-s * element(j, k)[pole], element(j, j)[pole])
        first[..., k][pole] = 0.0
    return first, pole


def _euler_second(first: np.ndarray, pole: np.ndarray, order: str) -> np.ndarray:
    """The other solution (a + pi, pi - b, c + pi), wrapped into (-pi, pi];
    the same as the first at the pole."""
    j = _euler_axes(order)[1]
    second = np.where(first > 0, first - np.pi, first + np.pi)
    middle = first[..., j]
    second[..., j] = np.where(middle >= 0, np.pi - middle, -np.pi - middle)
    return np.where(pole[..., None], first, second)


def _euler_pair(element, order: str) -> tuple[np.ndarray, np.ndarray]:
    """Both Euler solutions (..., 3) (see :func:`_euler_first`)."""
    first, pole = _euler_first(element, order)
    return first, _euler_second(first, pole, order)


def _matrix_elements(matrix: np.ndarray):
    """``element(row, column)`` of rotation matrices (..., 3, 3)."""
    return lambda row, column: matrix[..., row, column]


def _quaternion_elements(q: np.ndarray):
    """``element(row, column)`` of the rotation matrices of quaternions
    (..., 4), without building the matrices."""
    q = np.asarray(q, dtype=float)
    w = q[..., 0]
    vector = [q[..., 1], q[..., 2], q[..., 3]]
    scale = 2.0 / np.sum(q * q, axis=-1)

    def element(row: int, column: int) -> np.ndarray:
        if row == column:
            others = [vector[n] for n in range(3) if n != row]
            return 1.0 - scale * (others[0] * others[0] + others[1] * others[1])
        third = 3 - row - column
        sign = -1.0 if (column - row) % 3 == 1 else 1.0
        return scale * (vector[row] * vector[column] + sign * w * vector[third])
    return element


def matrix_to_euler(matrix: np.ndarray, order: str = "XYZ") -> np.ndarray:
    """Euler angles (..., 3) as (x, y, z) radians of rotation matrices.

    Of the two solutions the one with the smaller sum of absolute angles is
    returned, as Blender's ``Matrix.to_euler`` does.
    """
    return _smaller_euler(_matrix_elements(np.asarray(matrix, dtype=float)), order)


def quaternion_to_euler(q: np.ndarray, order: str = "XYZ") -> np.ndarray:
    """Euler angles (..., 3) of quaternions (..., 4), as ``Quaternion.to_euler``."""
    return _smaller_euler(_quaternion_elements(q), order)


def _smaller_euler(element, order: str) -> np.ndarray:
    """Of the two Euler solutions of ``element`` (see :func:`_euler_pair`),
    the one with the smaller sum of absolute angles."""
    first, second = _euler_pair(element, order)
    pick_second = (np.sum(np.abs(second), axis=-1) < np.sum(np.abs(first), axis=-1))
    return np.where(pick_second[..., None], second, first)


def euler_to_matrix(euler: np.ndarray, order: str = "XYZ") -> np.ndarray:
    """Rotation matrices (..., 3, 3) of Euler angles (..., 3) as (x, y, z)."""
    euler = np.asarray(euler, dtype=float)
    i, j, k, _ = _euler_axes(order)
    matrix = np.broadcast_to(np.eye(3), euler.shape[:-1] + (3, 3))
    for axis in (i, j, k):
        matrix = _axis_rotation(axis, euler[..., axis]) @ matrix
    return matrix


def _axis_rotation(axis: int, angle: np.ndarray) -> np.ndarray:
    """Matrices (..., 3, 3) rotating by ``angle`` about a coordinate axis."""
    c, s = np.cos(angle), np.sin(angle)
    matrix = np.zeros(np.shape(angle) + (3, 3))
    u, v = (axis + 1) % 3, (axis + 2) % 3
    matrix[..., axis, axis] = 1.0
    matrix[..., u, u] = c
    matrix[..., v, v] = c
    matrix[..., u, v] = -s
    matrix[..., v, u] = s
    return matrix


def _wrap(angle: np.ndarray) -> np.ndarray:
    """Angles shifted by whole turns into [-pi, pi] (in place where possible)."""
    angle -= (2 * np.pi) * np.round(angle * (1 / (2 * np.pi)))
    return angle


def continuous_euler(q: np.ndarray, order: str = "XYZ",
                     reference: np.ndarray | None = None) -> np.ndarray:
    """Euler angles (..., T, 3) of quaternions (..., T, 4), continuous in time.

    At every sample the one of the two equivalent Euler solutions closer to
    the previous sample is taken (so passing over the gimbal pole does not
    jump), then each angle is unwrapped so it never jumps by a full turn.
    ``reference`` (..., 3), for example the object's current Euler angles,
    sets the branch and the whole turns of the first sample.
    """
    first, pole = _euler_first(_quaternion_elements(q), order)
    steps = _wrap(np.diff(first, axis=-2))
    stay = np.abs(steps).sum(axis=-1)
    start_first = first[..., :1, :]
    start_second = _euler_second(start_first, pole[..., :1], order)
    if reference is None:
        start = np.abs(start_second).sum(axis=-1) < np.abs(start_first).sum(axis=-1)
    else:
        reference = np.asarray(reference, dtype=float)[..., None, :]
        start = (np.abs(_wrap(start_second - reference)).sum(axis=-1)
                 < np.abs(_wrap(start_first - reference)).sum(axis=-1))
    if stay.max(initial=0.0) < np.pi:
        # The two solutions are at least 2 pi apart (wrapped L1), so a step
        # shorter than pi never changes solution: keep the one chosen at the
        # start. Its steps are the first's with the middle angle reversed.
        middle = _euler_axes(order)[1]
        steps[..., middle] *= np.where(start, -1.0, 1.0)
        begin = np.where(start[..., None], start_second, start_first)
    else:
        # Whether to change solution at t does not depend on the one held at
        # t-1: the two swap roles under the step.
        second = _euler_second(first, pole, order)
        swap = np.abs(_wrap(second[..., 1:, :] - first[..., :-1, :])).sum(axis=-1)
        changes = np.concatenate((start, swap < stay), axis=-1)
        on_second = (np.cumsum(changes, axis=-1) & 1).astype(bool)
        euler = np.where(on_second[..., None], second, first)
        steps = _wrap(np.diff(euler, axis=-2))
        begin = euler[..., :1, :]
    if reference is not None:
        begin = reference + _wrap(begin - reference)
    # Integrate the steps (each within half a turn): no jump by a full turn.
    return np.concatenate((begin, begin + np.cumsum(steps, axis=-2)), axis=-2)


def axis_vector(axis: str) -> np.ndarray:
    """The unit vector (3,) of a signed axis name such as '-Y'."""
    if axis not in AXES:
        raise ValueError(f"axis must be one of {', '.join(AXES)}, got {axis!r}")
    vector = np.zeros(3)
    vector[_AXIS_INDEX[axis[-1]]] = -1.0 if axis.startswith("-") else 1.0
    return vector


def axis_basis(forward_axis: str = "-Y", up_axis: str = "Z") -> np.ndarray:
    """The rotation (3, 3) taking a rig's local axes onto the core body frame.

    It maps the rig's ``forward_axis`` onto +X and its ``up_axis`` onto +Z
    (the body frame: forward +X, left +Y, up +Z), so that
    ``object_world_rotation = core_body_rotation @ axis_basis(...)``.
    """
    forward = axis_vector(forward_axis)
    up = axis_vector(up_axis)
    if abs(float(forward @ up)) > 0.5:
        raise ValueError(f"forward axis {forward_axis} and up axis {up_axis} "
                         f"must be perpendicular")
    left = np.cross(up, forward)
    return np.stack((forward, left, up), axis=0)
