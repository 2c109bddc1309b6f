"""Rotations and quaternions: the one home of their formulas (pure: no ROS).

Quaternions are x, y, z, w as in ROS (geometry_msgs/Quaternion), unit norm, and rotate body
(FLU) vectors into the world (ENU) frame: v_world = R(q) v_body. The formulas are written once,
on tuples of floats (`rotation_from_quaternion`, `quaternion_from_rotation`, `heading_of`): the
per-step code of the controller and the conversions calls them directly (a numpy call costs more
than the arithmetic), the simulator compiles the same functions with numba, and the numpy forms
(`quaternion_to_matrix`, `matrix_to_quaternion`) wrap them.
"""
import math

import numpy as np

from quad_model.vector3 import Rotation, Vector3, rotate, rotate_inverse


def rotation_from_quaternion(q) -> Rotation:
    """Columns of the rotation of the unit quaternion q = (x, y, z, w) (body to world)."""
    x, y, z, w = q
    return ((1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y + z * w), 2.0 * (x * z - y * w)),
            (2.0 * (x * y - z * w), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z + x * w)),
            (2.0 * (x * z + y * w), 2.0 * (y * z - x * w), 1.0 - 2.0 * (x * x + y * y)))


def quaternion_from_rotation(rotation: Rotation) -> tuple[float, float, float, float]:
    """Unit quaternion (x, y, z, w), w >= 0, of a rotation given by its columns (Shepperd)."""
    (m00, m10, m20), (m01, m11, m21), (m02, m12, m22) = rotation
    trace = m00 + m11 + m22
    # Divide by the largest of the four candidate terms for numerical safety.
    if trace >= m00 and trace >= m11 and trace >= m22:
        s = 2.0 * math.sqrt(max(1.0 + trace, 0.0))
        q = ((m21 - m12) / s, (m02 - m20) / s, (m10 - m01) / s, 0.25 * s)
    elif m00 >= m11 and m00 >= m22:
        s = 2.0 * math.sqrt(max(1.0 + m00 - m11 - m22, 0.0))
        q = (0.25 * s, (m01 + m10) / s, (m02 + m20) / s, (m21 - m12) / s)
    elif m11 >= m22:
        s = 2.0 * math.sqrt(max(1.0 + m11 - m00 - m22, 0.0))
        q = ((m01 + m10) / s, 0.25 * s, (m12 + m21) / s, (m02 - m20) / s)
    else:
        s = 2.0 * math.sqrt(max(1.0 + m22 - m00 - m11, 0.0))
        q = ((m02 + m20) / s, (m12 + m21) / s, 0.25 * s, (m10 - m01) / s)
    n = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    if q[3] < 0.0:
        n = -n
    return (q[0] / n, q[1] / n, q[2] / n, q[3] / n)


def yaw_of_rotation(rotation: Rotation) -> float:
    """[rad] heading of the body x axis projected on the world xy plane."""
    b1 = rotation[0]
    return math.atan2(b1[1], b1[0])


def heading_of(q) -> float:
    """[rad] yaw of the body x axis of the unit quaternion q = (x, y, z, w), projected on the
    world xy plane (the first column of rotation_from_quaternion)."""
    x, y, z, w = q
    return math.atan2(2.0 * (x * y + z * w), 1.0 - 2.0 * (y * y + z * z))


def body_to_world(q, v: Vector3) -> Vector3:
    """R(q) v: a body (FLU) vector in world coordinates."""
    return rotate(rotation_from_quaternion(q), v)


def world_to_body(q, v: Vector3) -> Vector3:
    """R(q)^T v: a world vector in body (FLU) coordinates."""
    return rotate_inverse(rotation_from_quaternion(q), v)


def quaternion_to_matrix(q) -> np.ndarray:
    """3x3 rotation matrix of the unit quaternion q = (x, y, z, w)."""
    return np.array(rotation_from_quaternion(tuple(float(v) for v in q))).T


def matrix_to_quaternion(rotation) -> np.ndarray:
    """Unit quaternion (x, y, z, w), w >= 0, of a 3x3 rotation matrix."""
    columns = np.asarray(rotation, dtype=np.float64).T.tolist()
    return np.array(quaternion_from_rotation(tuple(tuple(c) for c in columns)))


def quaternion_from_yaw(yaw: float) -> np.ndarray:
    """(x, y, z, w) of a rotation by `yaw` [rad] about world z."""
    return np.array([0.0, 0.0, np.sin(yaw / 2), np.cos(yaw / 2)])


def hat(v) -> np.ndarray:
    """Skew-symmetric matrix with hat(a) @ b == cross(a, b)."""
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def vee(m) -> np.ndarray:
    """Inverse of hat for a skew-symmetric matrix."""
    return np.array([m[2, 1], m[0, 2], m[1, 0]])
