"""quad_model.rotations and vector3, the one home of the rotation formulas, against scipy's
independent implementation (scipy orders quaternions x, y, z, w too)."""
# Tolerances: both sides evaluate the same few products and sums of unit-size numbers (unit
# quaternions, rotation entries, O(1) vectors), each to within a few eps, so they agree to ~10 eps
# of the operands: atol 1e-15 (4.5 eps) where an entry is at most three products of unit terms
# and scipy computes it the same way, 1e-14 for rotated vectors of length ~2.4, and 1e-12 where a
# quaternion is recovered from a matrix (a sqrt of 1 + trace, whose rounding is amplified by 1/w
# for the smallest w drawn). Largest error seen over CPU kernels: below 1e-3 of each.
import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from quad_model import rotations, vector3

RNG_SEED = 5


def random_quaternions(count):
    q = np.random.default_rng(RNG_SEED).normal(size=(count, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True)


@pytest.mark.parametrize('q', random_quaternions(20))
def test_rotation_of_a_quaternion_is_scipys(q):
    expected = Rotation.from_quat(q).as_matrix()
    np.testing.assert_allclose(np.array(rotations.rotation_from_quaternion(q)).T, expected,
                               atol=1e-15)
    np.testing.assert_allclose(rotations.quaternion_to_matrix(q), expected, atol=1e-15)


@pytest.mark.parametrize('q', random_quaternions(20))
def test_quaternion_of_a_rotation_is_scipys_with_positive_w(q):
    matrix = Rotation.from_quat(q).as_matrix()
    expected = Rotation.from_matrix(matrix).as_quat(canonical=True)
    back = rotations.quaternion_from_rotation(rotations.rotation_from_quaternion(q))
    np.testing.assert_allclose(back, expected, atol=1e-12)
    np.testing.assert_allclose(rotations.matrix_to_quaternion(matrix), expected, atol=1e-12)
    assert back[3] >= 0


@pytest.mark.parametrize('q', random_quaternions(20))
def test_heading_and_frame_changes_are_scipys(q):
    body_x = Rotation.from_quat(q).apply([1.0, 0.0, 0.0])
    assert rotations.heading_of(q) == pytest.approx(math.atan2(body_x[1], body_x[0]), abs=1e-12)
    assert rotations.yaw_of_rotation(rotations.rotation_from_quaternion(q)) == pytest.approx(
        rotations.heading_of(q), abs=1e-12)
    v = (0.3, -1.2, 2.0)
    np.testing.assert_allclose(rotations.body_to_world(q, v), Rotation.from_quat(q).apply(v),
                               atol=1e-14)
    np.testing.assert_allclose(rotations.world_to_body(q, v),
                               Rotation.from_quat(q).inv().apply(v), atol=1e-14)


@pytest.mark.parametrize('angle', [0.0, 0.5, math.pi / 2, math.pi - 1e-9, -2.0])
def test_quaternion_from_yaw_is_scipys(angle):
    expected = Rotation.from_euler('z', angle).as_quat()
    np.testing.assert_allclose(rotations.quaternion_from_yaw(angle), expected, atol=1e-15)


def test_hat_is_the_cross_product_and_vee_its_inverse():
    rng = np.random.default_rng(RNG_SEED)
    a, b = rng.normal(size=3), rng.normal(size=3)
    np.testing.assert_allclose(rotations.hat(a) @ b, np.cross(a, b), atol=1e-15)
    np.testing.assert_array_equal(rotations.vee(rotations.hat(a)), a)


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
    matrix = Rotation.from_quat(q).as_matrix()
    columns = rotations.rotation_from_quaternion(q)
    np.testing.assert_allclose(vector3.rotate(columns, ta), matrix @ a, atol=1e-15)
    np.testing.assert_allclose(vector3.rotate_inverse(columns, ta), matrix.T @ a, atol=1e-15)
