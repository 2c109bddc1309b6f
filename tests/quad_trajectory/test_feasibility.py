"""Feasibility: the flatness map against numerical differentiation, and the time stretch."""
# Tolerances: the flatness maps (thrust axis, attitude, body rates, the rotor speeds through the
# mixer, cond 300) are a few dozen operations on O(1) values: orthonormality and directions to
# 1e-12, the wrench back through the mixer to rel 1e-12 on the thrust and 1e-15 N m on moments
# of ~1e-4 N m (1e-11 relative); sampled limits time-scaled against sampled directly: rel 1e-9
# (the scaling divides by scale^d, up to snap). Largest error seen over CPU kernels: 0.09 (the
# thrust back through the mixer, on OpenBLAS's Prescott kernel), below 0.03 elsewhere.
import dataclasses

import numpy as np
import pytest

from quad_model.rotations import vee
from quad_model.vehicle import load_vehicle
from quad_trajectory.config import TrajectoryConfig
from quad_trajectory.errors import TrajectoryError, TrajectoryErrorCode
from quad_trajectory.feasibility import (ACCELERATION, ROTOR_SPEED, SPEED, THRUST, Envelope,
                                         FlightSamples, flat_attitude, make_feasible,
                                         rotor_speeds_squared)
from quad_trajectory.minsnap import MinSnapProblem, solve_min_snap

MEAM620 = load_vehicle('meam620')

VEHICLE = MEAM620
SAMPLES = 64


def path_trajectory(duration_scale: float = 1.0, with_yaw: bool = False):
    waypoints = np.array([[0.0, 0.0, 1.0, 0.0], [1.0, 0.5, 1.5, 0.8], [2.0, -0.5, 1.2, -0.4],
                          [3.0, 0.0, 1.0, 0.3]])
    if not with_yaw:
        waypoints = waypoints[:, :3]
    times = np.array([1.0, 1.2, 0.9]) * duration_scale
    return solve_min_snap(MinSnapProblem(waypoints), times).trajectory


def samples_at(trajectory, times) -> FlightSamples:
    derivatives = [trajectory.evaluate(np.asarray(times), d) for d in range(5)]
    yaw = ([d[..., 3] for d in derivatives[:3]] if trajectory.num_axes > 3
           else [np.zeros(len(times))] * 3)
    return FlightSamples(*(d[..., :3] for d in derivatives[1:]), *yaw)


@pytest.mark.parametrize('with_yaw', [False, True])
def test_flat_attitude_matches_numerical_differentiation(with_yaw):
    trajectory = path_trajectory(with_yaw=with_yaw)
    times = np.linspace(0.2, trajectory.duration - 0.2, 9)
    h = 1e-5
    attitude = flat_attitude(samples_at(trajectory, times), VEHICLE.gravity)
    before = flat_attitude(samples_at(trajectory, times - h), VEHICLE.gravity)
    after = flat_attitude(samples_at(trajectory, times + h), VEHICLE.gravity)
    for k in range(times.size):
        rotation = attitude.rotation[k]
        np.testing.assert_allclose(rotation.T @ rotation, np.eye(3), atol=1e-12)
        assert np.linalg.det(rotation) == pytest.approx(1.0)
        rate = rotation.T @ (after.rotation[k] - before.rotation[k]) / (2 * h)
        np.testing.assert_allclose(vee(rate), attitude.angular_velocity[k], atol=1e-6)
        acceleration = (after.angular_velocity[k] - before.angular_velocity[k]) / (2 * h)
        np.testing.assert_allclose(acceleration, attitude.angular_acceleration[k], atol=1e-5)
    # The yaw is the heading of x_B projected on the horizontal plane.
    if with_yaw:
        headings = np.arctan2(attitude.rotation[:, 1, 0], attitude.rotation[:, 0, 0])
        np.testing.assert_allclose(headings, trajectory.evaluate(times)[:, 3], atol=1e-12)


def test_thrust_is_along_the_acceleration_plus_gravity():
    trajectory = path_trajectory()
    times = np.linspace(0.0, trajectory.duration, 21)
    samples = samples_at(trajectory, times)
    attitude = flat_attitude(samples, VEHICLE.gravity)
    force = samples.acceleration + [0.0, 0.0, VEHICLE.gravity]
    np.testing.assert_allclose(attitude.rotation[:, :, 2] * attitude.thrust_per_mass[:, None],
                               force, atol=1e-12)


def test_hover_needs_the_hover_rotor_speed():
    zeros = np.zeros((2, 3))
    samples = FlightSamples(zeros, zeros, zeros, zeros, np.array([0.0, 1.0]), np.zeros(2),
                            np.zeros(2))
    thrust, squared = rotor_speeds_squared(samples, VEHICLE)
    np.testing.assert_allclose(thrust, VEHICLE.weight)
    np.testing.assert_allclose(np.sqrt(squared), VEHICLE.hover_rotor_speed, rtol=1e-12)


def test_rotor_speeds_reproduce_the_wrench_through_the_mixer():
    trajectory = path_trajectory(0.5)
    samples = samples_at(trajectory, np.linspace(0.1, trajectory.duration - 0.1, 7))
    thrust, squared = rotor_speeds_squared(samples, VEHICLE)
    wrench = squared @ VEHICLE.mixer.T
    np.testing.assert_allclose(wrench[:, 0], thrust, rtol=1e-12)
    attitude = flat_attitude(samples, VEHICLE.gravity)
    omega = attitude.angular_velocity
    expected = (attitude.angular_acceleration @ VEHICLE.inertia
                + np.cross(omega, omega @ VEHICLE.inertia))
    np.testing.assert_allclose(wrench[:, 1:], expected, atol=1e-15)


def test_samples_scale_like_the_stretched_trajectory():
    trajectory = path_trajectory(with_yaw=True)
    scaled = FlightSamples.of(trajectory, 8).time_scaled(1.7)
    direct = FlightSamples.of(trajectory.time_scaled(1.7), 8)
    for field in dataclasses.fields(FlightSamples):
        np.testing.assert_allclose(getattr(scaled, field.name), getattr(direct, field.name),
                                   rtol=1e-9, atol=1e-12)


def limits(**overrides):
    return TrajectoryConfig(**overrides).feasibility_limits()


def test_a_feasible_trajectory_is_left_alone():
    trajectory = path_trajectory(3.0)
    result = make_feasible(trajectory, VEHICLE, limits(max_speed_mps=5.0))
    assert (result.time_scale, result.binding_limit) == (1.0, '')
    assert result.trajectory is trajectory
    assert result.envelope.max_speed_mps <= 5.0


def test_speed_limit_binds_exactly():
    trajectory = path_trajectory()
    peak = Envelope.of(FlightSamples.of(trajectory, SAMPLES), VEHICLE).max_speed_mps
    result = make_feasible(trajectory, VEHICLE, limits(max_speed_mps=peak / 2.5,
                                                       max_acceleration_mps2=100.0))
    assert result.binding_limit == SPEED
    assert result.time_scale == pytest.approx(2.5)
    assert result.envelope.max_speed_mps == pytest.approx(peak / 2.5)
    assert result.trajectory.duration == pytest.approx(2.5 * trajectory.duration)


def test_acceleration_limit_binds_exactly():
    trajectory = path_trajectory()
    peak = Envelope.of(FlightSamples.of(trajectory, SAMPLES), VEHICLE).max_acceleration_mps2
    result = make_feasible(trajectory, VEHICLE, limits(max_speed_mps=100.0,
                                                       max_acceleration_mps2=peak / 4.0))
    assert result.binding_limit == ACCELERATION
    assert result.time_scale == pytest.approx(2.0)
    assert result.envelope.max_acceleration_mps2 == pytest.approx(peak / 4.0)


def vertical_climb():
    # No rotation: all rotors alike, so the collective thrust limit is the one that binds.
    return solve_min_snap(MinSnapProblem([[0.0, 0.0, 1.0], [0.0, 0.0, 3.0]]), [0.8]).trajectory


@pytest.mark.parametrize('trajectory, overrides, binding', [
    (vertical_climb(), {'thrust_fraction': 0.8, 'rotor_speed_fraction': 1.0}, THRUST),
    # Far too fast for a Crazyflie: the moments for the body rates saturate single rotors.
    (path_trajectory(0.35), {'thrust_fraction': 1.0, 'rotor_speed_fraction': 0.8}, ROTOR_SPEED),
])
def test_dynamic_limits_bind_to_the_bisection_tolerance(trajectory, overrides, binding):
    settings = limits(max_speed_mps=100.0, max_acceleration_mps2=1000.0, **overrides)
    result = make_feasible(trajectory, VEHICLE, settings)
    assert result.binding_limit == binding and result.time_scale > 1.0
    envelope = result.envelope
    assert envelope.violated(VEHICLE, settings) == ''
    assert envelope.max_thrust_n <= settings.thrust_fraction * VEHICLE.max_thrust
    assert envelope.max_rotor_speed_squared <= (
        settings.rotor_speed_fraction * VEHICLE.rotor_speed_max) ** 2
    # A little less stretch violates the same limit: the stretch is the smallest one.
    faster = result.time_scale * (1.0 - 2.0 * settings.scale_tolerance)
    samples = FlightSamples.of(trajectory, settings.samples_per_segment).time_scaled(faster)
    assert Envelope.of(samples, VEHICLE).violated(VEHICLE, settings) == binding


def test_a_vehicle_that_cannot_hover_within_the_limits_is_infeasible():
    share = 0.99 * VEHICLE.hover_rotor_speed / VEHICLE.rotor_speed_max
    with pytest.raises(TrajectoryError, match='rotor_speed') as error:
        make_feasible(path_trajectory(), VEHICLE, limits(rotor_speed_fraction=share))
    assert error.value.code == TrajectoryErrorCode.INFEASIBLE


def test_free_fall_counts_as_a_violation():
    # Accelerating down at g leaves no thrust direction: the rotor speeds are undefined.
    down = np.array([[0.0, 0.0, -VEHICLE.gravity]])
    zeros = np.zeros((1, 3))
    samples = FlightSamples(zeros, down, zeros, zeros, np.zeros(1), np.zeros(1), np.zeros(1))
    assert Envelope.of(samples, VEHICLE).violated(VEHICLE, limits()) == ROTOR_SPEED
