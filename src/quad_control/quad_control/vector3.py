"""3-vector and rotation arithmetic on tuples of Python floats (no numpy), for the control loop.

The controller runs once per odometry message at 500 Hz inside the lock-step loop, so its cost is
part of every simulation step. For 3-vectors a numpy call costs about 1-15 us (np.cross ~15 us)
while the same tuple arithmetic costs ~0.15 us, so the hot path works on tuples.

A rotation is a tuple of its three columns (b1, b2, b3): the body axes in world coordinates, so
R @ v = b1 v_x + b2 v_y + b3 v_z and R^T @ w = (b1.w, b2.w, b3.w).
"""
import math

Vector3 = tuple[float, float, float]
Rotation = tuple[Vector3, Vector3, Vector3]

E3: Vector3 = (0.0, 0.0, 1.0)


def add(a: Vector3, b: Vector3) -> Vector3:
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def sub(a: Vector3, b: Vector3) -> Vector3:
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def scale(s: float, a: Vector3) -> Vector3:
    return (s * a[0], s * a[1], s * a[2])


def multiply(a: Vector3, b: Vector3) -> Vector3:
    """Element-wise product (diagonal gain or inertia times a vector)."""
    return (a[0] * b[0], a[1] * b[1], a[2] * b[2])


def dot(a: Vector3, b: Vector3) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def cross(a: Vector3, b: Vector3) -> Vector3:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def norm(a: Vector3) -> float:
    return math.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])


def rotate(rotation: Rotation, v: Vector3) -> Vector3:
    """R @ v: a body vector in world coordinates."""
    b1, b2, b3 = rotation
    return (b1[0] * v[0] + b2[0] * v[1] + b3[0] * v[2],
            b1[1] * v[0] + b2[1] * v[1] + b3[1] * v[2],
            b1[2] * v[0] + b2[2] * v[1] + b3[2] * v[2])


def rotate_inverse(rotation: Rotation, w: Vector3) -> Vector3:
    """R^T @ w: a world vector in body coordinates."""
    b1, b2, b3 = rotation
    return (dot(b1, w), dot(b2, w), dot(b3, w))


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


def attitude_error(desired: Rotation, actual: Rotation) -> Vector3:
    """e_R = vee(R_d^T R - R^T R_d) / 2 (Lee et al. 2010), body frame; |e_R| = sin(angle)."""
    d1, d2, d3 = desired
    b1, b2, b3 = actual
    return (0.5 * (dot(d3, b2) - dot(b3, d2)),
            0.5 * (dot(d1, b3) - dot(b1, d3)),
            0.5 * (dot(d2, b1) - dot(b2, d1)))
