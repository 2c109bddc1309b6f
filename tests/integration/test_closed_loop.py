"""Closed-loop flights in pure Python: quad_sim's simulator (1 kHz RK4) and the controller at
500 Hz, the issue's accuracy targets, large-tilt recovery and rotor saturation."""
import dataclasses
import math

import numpy as np
import pytest

from quad_control.config import ControllerGains
from quad_control.controller import SE3Controller
from quad_harness.closed_loop import fly
from quad_model.flat_outputs import FlatOutputs, TrajectoryEvaluator
from quad_model.state import VehicleState
from quad_model.vehicle import load_vehicle
from quad_sim.simulator import QuadrotorSimulator, SimulatorConfig
from tests.quad_control.references import Helix, square_trajectory, state_on
from tests.quad_control.test_stability import CRAZYFLIE, LAG_TOLERANT

MEAM620 = load_vehicle('meam620')

PARAMS = MEAM620
CONTROL_RATE_HZ = 500.0
# No world: the flight is in the z = 0 plane, so the floor is switched off.
FREE_SPACE = SimulatorConfig(physics_rate_hz=1000.0, ground=False)
RMS_LIMIT, MAX_LIMIT = 0.01, 0.03  # [m] the seed's targets
# [m] (RMS, max) measured on this project's machine (2026-12-15, with the integral action and
# the aerodynamics of issue 11); the tests allow ten times as
# much, so that a regression far below the targets still fails.
MEASURED = {'square': (2.039e-6, 3.430e-6), 'seed square': (7.240e-3, 9.337e-3),
            'helix': (1.552e-7, 1.764e-7), 'lagged square': (6.897e-5, 1.410e-4)}
MARGIN = 10.0


def assert_tracks_as_measured(log, flight: str) -> None:
    rms, maximum = MEASURED[flight]
    assert log.position_error_rms() <= MARGIN * rms, f'{flight}: {log.position_error_rms()}'
    assert log.position_error_max() <= MARGIN * maximum, f'{flight}: {log.position_error_max()}'


def hovering_at(position, params=PARAMS, config=FREE_SPACE, orientation=(0.0, 0.0, 0.0, 1.0)):
    state = VehicleState(position=position, orientation=orientation,
                         rotor_speeds=[params.hover_rotor_speed] * 4)
    return QuadrotorSimulator(params, config, initial_state=state)


def fly_square(gains=ControllerGains(), params=PARAMS, config=FREE_SPACE, duration=8.0):
    evaluator = TrajectoryEvaluator(square_trajectory())
    return fly(hovering_at((0.0, 0.0, 0.0), params, config), SE3Controller(params, gains),
               evaluator.at, duration, CONTROL_RATE_HZ)


@pytest.fixture(scope='module')
def square_flights():
    return {law: fly_square(ControllerGains(law=law)) for law in ('geometric', 'seed')}


def test_min_snap_square_from_hover_meets_the_accuracy_targets(square_flights):
    log = square_flights['geometric']
    assert not log.crashed and log.times[-1] == pytest.approx(8.0 - 1 / CONTROL_RATE_HZ)
    assert log.position_error_rms() <= RMS_LIMIT
    assert log.position_error_max() <= MAX_LIMIT
    assert_tracks_as_measured(log, 'square')
    assert not log.saturated.any()
    np.testing.assert_allclose(log.positions[-1], (0.0, 5.0, 0.0), atol=MAX_LIMIT)


def test_feed_forward_law_beats_the_seed_law(square_flights):
    geometric, seed = square_flights['geometric'], square_flights['seed']
    # The seed law has no body-rate feed-forward, so it lags on the turns; it still flies.
    assert seed.position_error_max() < 0.1
    assert_tracks_as_measured(seed, 'seed square')
    assert geometric.position_error_rms() < seed.position_error_rms() / 10
    assert geometric.position_error_max() < seed.position_error_max() / 10


def test_helix_with_turning_heading():
    helix = Helix(radius=1.0, rate=1.5, climb=0.2, yaw_rate=0.5)
    start = state_on(helix.at(0.0), PARAMS)
    simulator = QuadrotorSimulator(PARAMS, FREE_SPACE, initial_state=start)
    log = fly(simulator, SE3Controller(PARAMS), helix.at, 6.0,
              CONTROL_RATE_HZ)
    assert_tracks_as_measured(log, 'helix')
    yaw_final = 2 * math.atan2(log.orientations[-1, 2], log.orientations[-1, 3])
    yaw_expected = helix.at(log.times[-1]).yaw
    assert math.remainder(yaw_final - yaw_expected, 2 * math.pi) == pytest.approx(0.0, abs=0.01)


def quaternion_about(axis, degrees):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    half = math.radians(degrees) / 2
    return (*(axis * math.sin(half)), math.cos(half))


# With the integral action the excursion winds the estimate up, which then decays with the
# slowest PID pole (-1.7 rad/s): settled 2 s later (measured at 4 s: 0.7 mm, 0.01 deg).
@pytest.mark.parametrize('integral, settled_after', [(False, 2.0), (True, 4.0)])
@pytest.mark.parametrize('axis', [(1.0, 0.0, 0.0), (1.0, -1.0, 0.0)])
def test_recovers_from_a_30_degree_tilt(axis, integral, settled_after):
    simulator = hovering_at((0.0, 0.0, 1.0), orientation=quaternion_about(axis, 30.0))
    hover = FlatOutputs.hover((0.0, 0.0, 1.0))
    controller = SE3Controller(PARAMS, ControllerGains(integral=integral))
    log = fly(simulator, controller, lambda t: hover, settled_after + 1.0, CONTROL_RATE_HZ)
    assert log.tilt_angles()[0] == pytest.approx(math.radians(30.0))
    assert log.position_error_max() < 0.2, 'a brief excursion only'
    late = log.times > settled_after
    assert log.position_errors[late].max() < 1e-3
    assert log.tilt_angles()[late].max() < math.radians(0.1)
    assert not log.saturated.any()


# The integral action settles a second later (measured 3.9 mm at 4 s, 0.2 mm at 3 s without).
@pytest.mark.parametrize('integral, settled_after', [(False, 3.0), (True, 4.0)])
def test_rights_itself_from_upside_down(integral, settled_after):
    # Zero thrust demand while inverted: the mixer must still give roll authority.
    simulator = hovering_at((0.0, 0.0, 10.0), orientation=quaternion_about((1, 0, 0), 150.0))
    hover = FlatOutputs.hover((0.0, 0.0, 10.0))
    controller = SE3Controller(PARAMS, ControllerGains(integral=integral))
    log = fly(simulator, controller, lambda t: hover, settled_after + 2.0, CONTROL_RATE_HZ)
    assert log.saturated.any()
    assert log.tilt_angles()[log.times > 1.5].max() < math.radians(10.0)
    assert log.positions[:, 2].min() > 9.0
    assert log.position_error_max(since=settled_after) < 0.01


def test_saturating_step_does_not_diverge():
    # A 5 m step asks for ~80 m/s^2: the force limit and the mixer saturate, then it settles.
    simulator = hovering_at((0.0, 0.0, 1.0))
    target = FlatOutputs.hover((5.0, 0.0, 1.0))
    log = fly(simulator, SE3Controller(PARAMS), lambda t: target, 6.0, CONTROL_RATE_HZ)
    assert log.force_limited.any()
    assert log.tilt_angles().max() < ControllerGains().max_tilt + math.radians(10.0)
    assert log.positions[:, 2].min() > 0.8, 'vertical priority: little height lost'
    assert log.position_error_max(since=5.0) < 0.01


def test_weak_rotors_saturate_on_a_fast_square_without_diverging():
    # The square in 5 s instead of 8 with rotors limited to 1900 rad/s (14 % thrust margin over
    # the weight): the demand exceeds the rotors for seconds; it lags, then settles.
    weak = dataclasses.replace(MEAM620, rotor_speed_max=1900.0)
    trajectory = square_trajectory().time_scaled(5.0 / 8.0)
    evaluator = TrajectoryEvaluator(trajectory)
    log = fly(hovering_at((0.0, 0.0, 0.0), weak), SE3Controller(weak),
              evaluator.at, trajectory.duration + 4.0, CONTROL_RATE_HZ)
    assert log.saturated.sum() > 100 and log.force_limited.any()
    assert np.all(np.isfinite(log.positions)) and not log.crashed
    assert log.position_error_max() < 0.5
    assert log.position_error_max(since=trajectory.duration + 3.0) < 0.01


def test_lag_tolerant_gains_fly_the_square_with_rotorpy_motor_lag():
    # 72 ms first-order motor lag (rotorpy's tau_m) and X layout, with the slower attitude gains
    # of config/controller_crazyflie.yaml: the feed-forward keeps the error small.
    log = fly_square(gains=LAG_TOLERANT, params=CRAZYFLIE, config=SimulatorConfig(
        physics_rate_hz=1000.0, ground=False, motor_lag=True, drag=True))
    assert_tracks_as_measured(log, 'lagged square')
