"""Desired attitude and its feed-forward rates agree with finite differences of R_d(t)."""
# Tolerances: rotations are built from unit vectors by cross products and normalisations, so an
# orthonormality defect or a direction is carried to a few eps; atol 1e-12 (4500 eps) covers the
# extra rounding of the derivative terms without hiding a wrong formula (which shows at 1e-3 and
# above). The attitude error of two rotations is 1/2 vee(Ra^T Rb - Rb^T Ra), 6 products a term:
# 1e-14. Largest error seen over CPU kernels: 0.03 of these.
import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from quad_control.attitude import attitude_error, desired_attitude
from quad_model import rotations

IDENTITY = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
EPS = 1e-3


def force(t):
    """A smooth desired force (m/s^2) and its first two derivatives, well away from zero."""
    f = np.array([2.0 * math.sin(1.3 * t), -1.5 * math.cos(0.7 * t), 9.81 + math.sin(2.0 * t)])
    df = np.array([2.6 * math.cos(1.3 * t), 1.05 * math.sin(0.7 * t), 2.0 * math.cos(2.0 * t)])
    ddf = np.array([-3.38 * math.sin(1.3 * t), 0.735 * math.cos(0.7 * t),
                    -4.0 * math.sin(2.0 * t)])
    return f, df, ddf


def yaw(t):
    return 0.4 * math.sin(t) + 0.2 * t, 0.4 * math.cos(t) + 0.2, -0.4 * math.sin(t)


def attitude_at(t):
    f, df, ddf = force(t)
    psi, dpsi, ddpsi = yaw(t)
    return desired_attitude(tuple(f), tuple(df), tuple(ddf), psi, dpsi, ddpsi, IDENTITY,
                            1e-3, 1e-3)


def matrix(desired):
    return np.array(desired.rotation).T


@pytest.mark.parametrize('t', [0.0, 0.8, 2.1, 3.7])
def test_rotation_points_thrust_along_the_force_with_the_yaw_heading(t):
    desired = attitude_at(t)
    r = matrix(desired)
    np.testing.assert_allclose(r.T @ r, np.eye(3), atol=1e-12)
    assert np.linalg.det(r) == pytest.approx(1.0)
    f = force(t)[0]
    np.testing.assert_allclose(r[:, 2], f / np.linalg.norm(f), atol=1e-12)
    # b1 lies in the vertical plane of the heading c1 (b2 is orthogonal to c1).
    psi = yaw(t)[0]
    assert r[:, 1] @ [math.cos(psi), math.sin(psi), 0.0] == pytest.approx(0.0, abs=1e-12)
    assert r[:, 0] @ [math.cos(psi), math.sin(psi), 0.0] > 0


@pytest.mark.parametrize('t', [0.0, 0.8, 2.1, 3.7])
def test_body_rates_match_finite_differences(t):
    r_minus, r, r_plus = (matrix(attitude_at(t + dt)) for dt in (-EPS, 0.0, EPS))
    expected = rotations.vee(r.T @ (r_plus - r_minus) / (2 * EPS))
    np.testing.assert_allclose(attitude_at(t).angular_velocity, expected, atol=1e-5)


@pytest.mark.parametrize('t', [0.0, 0.8, 2.1, 3.7])
def test_angular_acceleration_matches_finite_differences(t):
    w_minus, w_plus = (np.array(attitude_at(t + dt).angular_velocity) for dt in (-EPS, EPS))
    np.testing.assert_allclose(attitude_at(t).angular_acceleration,
                               (w_plus - w_minus) / (2 * EPS), atol=1e-5)


def test_commanded_free_fall_keeps_the_current_thrust_axis():
    tilted = tuple(map(tuple, rotations.quaternion_to_matrix(
        [math.sin(0.2), 0.0, 0.0, math.cos(0.2)]).T))
    desired = desired_attitude((0.0, 0.0, 1e-6), (1.0, 2.0, 3.0), (0.0, 0.0, 0.0), 0.0, 0.0, 0.0,
                               tilted, 1e-3, 1e-3)
    np.testing.assert_allclose(desired.rotation[2], tilted[2])
    assert desired.angular_velocity == (0.0, 0.0, 0.0)
    r = np.array(desired.rotation).T
    np.testing.assert_allclose(r.T @ r, np.eye(3), atol=1e-12)


def test_thrust_along_the_heading_takes_the_heading_from_the_body():
    # Force along +x with yaw 0: b3_d parallel to c1, the construction is singular.
    desired = desired_attitude((5.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 0.0, 0.0, 0.0,
                               IDENTITY, 1e-3, 1e-3)
    r = np.array(desired.rotation).T
    assert np.all(np.isfinite(r))
    np.testing.assert_allclose(r[:, 2], [1.0, 0.0, 0.0])
    np.testing.assert_allclose(r.T @ r, np.eye(3), atol=1e-12)


def test_attitude_error_is_the_sine_of_the_angle_about_the_axis():
    axis = np.array([1.0, 2.0, -0.5]) / np.linalg.norm([1.0, 2.0, -0.5])
    angle = 0.7
    actual = Rotation.from_rotvec(angle * axis).as_matrix()
    identity = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
    error = attitude_error(identity, tuple(map(tuple, actual.T)))
    np.testing.assert_allclose(error, math.sin(angle) * axis, atol=1e-14)
    # Matches the definition vee(R_d^T R - R^T R_d) / 2 for two arbitrary rotations.
    ra, rb = Rotation.random(2, random_state=5).as_matrix()
    expected = rotations.vee(ra.T @ rb - rb.T @ ra) / 2
    np.testing.assert_allclose(attitude_error(tuple(map(tuple, ra.T)), tuple(map(tuple, rb.T))),
                               expected, atol=1e-14)
