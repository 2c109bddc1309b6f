"""3-vector arithmetic on tuples of Python floats (no numpy), for the per-step code.

The controller runs once per odometry message at 500 Hz inside the lock-step loop, so its cost is
part of every simulation step. For 3-vectors a numpy call costs about 1-15 us (np.cross ~15 us)
while the same tuple arithmetic costs ~0.15 us, so the hot path works on tuples.

A rotation is a tuple of its three columns (b1, b2, b3): the body axes in world coordinates, so
R @ v = b1 v_x + b2 v_y + b3 v_z and R^T @ w = (b1.w, b2.w, b3.w) (quad_model.rotations builds
them from quaternions).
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
