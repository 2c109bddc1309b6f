"""SE3Controller: equilibrium, the two moment laws term by term, limits and feed-forward."""
# Tolerances: the law is a few hundred float64 operations on values of the vehicle's working
# scale (the weight, the moment authority, rates of a few rad/s), so an output is carried to ~1e-13
# of that scale; compared with the same formula written out here, rtol 1e-12 (or 1e-10 where the
# expected side sums terms ten times its result) and an atol of 1e-15 N m (1e-11 of the moment
# scale of ~1e-4 N m) where a moment is near zero. Errors of zero are exact zeros of the law (no
# error at the reference): 1e-12. Largest error seen over CPU kernels: below 1e-3 of each.
import math

import numpy as np
import pytest

from quad_control.config import ControllerGains
from quad_control.controller import SE3Controller
from quad_model.flat_outputs import FlatOutputs
from quad_model.rotations import quaternion_to_matrix
from quad_model.state import VehicleState
from quad_model.vehicle import load_vehicle
from tests.numerics import EPS
from tests.quad_control.references import Helix, state_on

MEAM620 = load_vehicle('meam620')

PARAMS = MEAM620
GAINS = ControllerGains()
SEED = ControllerGains(law='seed')
INERTIA = np.diag([PARAMS.inertia_xx, PARAMS.inertia_yy, PARAMS.inertia_zz])


@pytest.mark.parametrize('gains', [GAINS, SEED], ids=['geometric', 'seed'])
def test_hover_on_the_reference_gives_the_hover_speed(gains):
    state = VehicleState(position=[1.0, 2.0, 3.0])
    output = SE3Controller(PARAMS, gains).compute(state, FlatOutputs.hover([1.0, 2.0, 3.0]))
    assert output.thrust == pytest.approx(PARAMS.weight)
    np.testing.assert_allclose(output.moments, 0.0, atol=1e-18)
    np.testing.assert_allclose(output.rotor_speeds, PARAMS.hover_rotor_speed, rtol=1e-12)
    assert not output.saturated
    assert output.position_error == (0.0, 0.0, 0.0)


def test_position_error_tilts_the_thrust_back_towards_the_reference():
    state = VehicleState(position=[0.1, 0.0, -0.05])
    output = SE3Controller(PARAMS).compute(state, FlatOutputs.hover([0.0, 0.0, 0.0]))
    b3_desired = np.array(output.desired_rotation[2])
    assert b3_desired[0] < 0 and b3_desired[2] > 0.9
    assert output.thrust > PARAMS.weight, 'below the reference: climb'
    assert output.moments[1] < 0, 'pitch towards -x: negative moment about y'
    np.testing.assert_allclose(output.position_error, [0.1, 0.0, -0.05])


def tilted_spinning_state():
    q = np.array([0.1, -0.2, 0.3, 0.9])
    return VehicleState(position=[0.2, -0.1, 1.0], velocity=[0.3, 0.1, -0.2],
                        orientation=q / np.linalg.norm(q), angular_velocity=[1.0, -2.0, 3.0])


REFERENCE = FlatOutputs(position=(0.0, 0.0, 1.0), velocity=(1.0, 0.0, 0.0),
                        acceleration=(0.5, -0.3, 0.2), jerk=(1.0, 0.5, -0.4),
                        snap=(-2.0, 1.0, 0.5), yaw=0.4, yaw_rate=0.3, yaw_acceleration=-0.1)


def test_geometric_law_term_by_term():
    state = tilted_spinning_state()
    output = SE3Controller(PARAMS, GAINS).compute(state, REFERENCE)
    rotation = quaternion_to_matrix(state.orientation)
    rotation_desired = np.array(output.desired_rotation).T
    w = state.angular_velocity
    w_desired = rotation.T @ rotation_desired @ np.array(output.desired_angular_velocity)
    alpha_desired = rotation.T @ rotation_desired @ np.array(output.desired_angular_acceleration)
    e_rotation = 0.5 * np.array(output.attitude_error)
    e_w = w - w_desired
    np.testing.assert_allclose(output.angular_velocity_error, e_w, atol=1e-12)
    expected = (INERTIA @ (-np.array(GAINS.attitude_gain) * 2 * e_rotation
                           - np.array(GAINS.angular_rate_gain) * e_w
                           - np.cross(w, w_desired) + alpha_desired)
                + np.cross(w, INERTIA @ w))
    np.testing.assert_allclose(output.moments, expected, rtol=1e-10, atol=1e-15)
    # Thrust: the desired force projected on the current body z axis.
    force = (-np.array(GAINS.position_gain) * output.position_error
             - np.array(GAINS.velocity_gain) * output.velocity_error
             + REFERENCE.acceleration + [0.0, 0.0, PARAMS.gravity])
    assert output.thrust == pytest.approx(PARAMS.mass * force @ rotation[:, 2])
    np.testing.assert_allclose(rotation_desired[:, 2], force / np.linalg.norm(force))


def test_seed_law_is_the_plain_moment_law():
    state = tilted_spinning_state()
    geometric = SE3Controller(PARAMS, GAINS).compute(state, REFERENCE)
    seed = SE3Controller(PARAMS, SEED).compute(state, REFERENCE)
    expected = (-np.array(SEED.seed_attitude_gain) * np.array(seed.attitude_error)
                - np.array(SEED.seed_angular_rate_gain) * state.angular_velocity)
    np.testing.assert_allclose(seed.moments, expected, rtol=1e-12)
    assert seed.thrust == pytest.approx(geometric.thrust)
    assert seed.desired_rotation == geometric.desired_rotation


def test_on_a_flat_trajectory_the_errors_vanish_and_the_moment_is_pure_feed_forward():
    reference = Helix().at(0.7)
    state = state_on(reference, PARAMS)
    output = SE3Controller(PARAMS).compute(state, reference)
    for error in (output.position_error, output.velocity_error, output.attitude_error,
                  output.angular_velocity_error):
        np.testing.assert_allclose(error, 0.0, atol=1e-12)
    w = state.angular_velocity
    expected = INERTIA @ np.array(output.desired_angular_acceleration) + np.cross(w, INERTIA @ w)
    np.testing.assert_allclose(output.moments, expected, rtol=1e-9, atol=1e-15)
    force = np.array(reference.acceleration) + [0.0, 0.0, PARAMS.gravity]
    assert output.thrust == pytest.approx(PARAMS.mass * np.linalg.norm(force))


@pytest.mark.parametrize('max_tilt', [0.5, GAINS.max_tilt])
def test_a_huge_position_error_is_limited_with_vertical_priority(max_tilt):
    controller = SE3Controller(PARAMS, ControllerGains(max_tilt=max_tilt))
    output = controller.compute(VehicleState(position=[-50.0, 0.0, 0.0]),
                                FlatOutputs.hover([0.0, 0.0, 0.0]))
    b3_desired = np.array(output.desired_rotation[2])
    assert b3_desired[0] > 0 and b3_desired[1] == pytest.approx(0.0)
    # Level vehicle: the thrust is the vertical part of the force, which keeps holding the weight.
    assert output.thrust == pytest.approx(PARAMS.weight)
    # The tilt is the smaller of max_tilt and what the rotors' maximum thrust allows.
    max_force = controller.mixer.max_thrust / PARAMS.mass
    thrust_tilt = math.atan(math.sqrt(max_force ** 2 - PARAMS.gravity ** 2) / PARAMS.gravity)
    assert math.acos(b3_desired[2]) == pytest.approx(min(max_tilt, thrust_tilt))


def test_commanded_fall_keeps_the_thrust_axis_upright():
    state = VehicleState(position=[0.0, 0.0, 100.0], velocity=[3.0, 0.0, 0.0])
    output = SE3Controller(PARAMS).compute(state, FlatOutputs.hover([0.0, 0.0, 0.0]))
    b3_desired = np.array(output.desired_rotation[2])
    assert b3_desired[2] > 0.49, 'never asks to point the thrust down'
    # The vertical demand is held at its floor, and a level vehicle's thrust is that vertical
    # part: one product, exact to an ulp.
    assert output.force_limited
    assert output.thrust == pytest.approx(PARAMS.mass * ControllerGains().min_force_norm,
                                          rel=4 * EPS)


def test_gyroscopic_term_cancels_euler_coupling():
    # With (almost) no feedback and a hover reference, a spinning vehicle gets exactly the
    # moment w x Jw that cancels the coupling in Euler's equation (the seed law has none).
    spin = VehicleState(angular_velocity=[2.0, 1.0, 5.0])
    output = SE3Controller(PARAMS, ControllerGains(attitude_gain=(1e-9,) * 3,
                                                   angular_rate_gain=(1e-9,) * 3)
                           ).compute(spin, FlatOutputs.hover([0.0, 0.0, 0.0]))
    w = spin.angular_velocity
    # tolerance: model (the 1e-9 gains still feed back 1e-9 of the rates)
    np.testing.assert_allclose(output.moments, np.cross(w, INERTIA @ w), rtol=1e-6,
                               atol=1e-12)
