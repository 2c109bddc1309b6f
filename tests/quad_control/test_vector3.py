"""The tuple arithmetic of the control loop agrees with numpy and quad_common.rotations."""
import math

import numpy as np
import pytest

from quad_common import rotations
from quad_control import vector3

RNG_SEED = 5


def random_quaternions(count):
    q = np.random.default_rng(RNG_SEED).normal(size=(count, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True)


@pytest.mark.parametrize('q', random_quaternions(20))
def test_rotation_columns_match_the_shared_matrix(q):
    columns = vector3.rotation_from_quaternion(q)
    np.testing.assert_allclose(np.array(columns).T, rotations.quaternion_to_matrix(q),
                               atol=1e-15)


@pytest.mark.parametrize('q', random_quaternions(20))
def test_quaternion_round_trip_with_positive_w(q):
    back = vector3.quaternion_from_rotation(vector3.rotation_from_quaternion(q))
    expected = q if q[3] >= 0 else -q
    np.testing.assert_allclose(back, expected, atol=1e-12)
    assert back[3] >= 0


@pytest.mark.parametrize('angle', [0.0, 0.5, math.pi / 2, math.pi - 1e-9, -2.0])
def test_yaw_of_a_pure_yaw_rotation(angle):
    rotation = vector3.rotation_from_quaternion(rotations.quaternion_from_yaw(angle))
    assert vector3.yaw_of_rotation(rotation) == pytest.approx(math.atan2(math.sin(angle),
                                                                         math.cos(angle)))


def test_vector_operations_match_numpy():
    rng = np.random.default_rng(RNG_SEED)
    a, b = rng.normal(size=3), rng.normal(size=3)
    ta, tb = tuple(a.tolist()), tuple(b.tolist())
    np.testing.assert_allclose(vector3.cross(ta, tb), np.cross(a, b), atol=1e-15)
    assert vector3.dot(ta, tb) == pytest.approx(a @ b)
    assert vector3.norm(ta) == pytest.approx(np.linalg.norm(a))
    np.testing.assert_allclose(vector3.add(ta, tb), a + b)
    np.testing.assert_allclose(vector3.sub(ta, tb), a - b)
    np.testing.assert_allclose(vector3.multiply(ta, tb), a * b)
    np.testing.assert_allclose(vector3.scale(2.5, ta), 2.5 * a)
    q = random_quaternions(1)[0]
    matrix = rotations.quaternion_to_matrix(q)
    columns = vector3.rotation_from_quaternion(q)
    np.testing.assert_allclose(vector3.rotate(columns, ta), matrix @ a, atol=1e-15)
    np.testing.assert_allclose(vector3.rotate_inverse(columns, ta), matrix.T @ a, atol=1e-15)


def test_attitude_error_is_the_sine_of_the_angle_about_the_axis():
    axis = np.array([1.0, 2.0, -0.5]) / np.linalg.norm([1.0, 2.0, -0.5])
    angle = 0.7
    q = np.concatenate([axis * math.sin(angle / 2), [math.cos(angle / 2)]])
    actual = vector3.rotation_from_quaternion(q)
    identity = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
    error = vector3.attitude_error(identity, actual)
    np.testing.assert_allclose(error, math.sin(angle) * axis, atol=1e-14)
    # Matches the definition vee(R_d^T R - R^T R_d) / 2 for two arbitrary rotations.
    qa, qb = random_quaternions(2)
    ra, rb = rotations.quaternion_to_matrix(qa), rotations.quaternion_to_matrix(qb)
    expected = rotations.vee(ra.T @ rb - rb.T @ ra) / 2
    np.testing.assert_allclose(
        vector3.attitude_error(vector3.rotation_from_quaternion(qa),
                               vector3.rotation_from_quaternion(qb)), expected, atol=1e-14)
