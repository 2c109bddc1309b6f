"""quad_bringup.compiled_loop flies what quad_bringup.closed_loop's `fly` flies: the same
periods, commands, flags, end state, integral state and crash, from the same kernels.

Tolerance: the only arithmetic that differs is the reference polynomial, a loop here against
numpy's matrix product there (another summation order, perhaps fused multiply-adds): ~1e-16
relative per reference value. The closed loop is stable, so such a perturbation stays of its
size times the loop's gain from reference to state (~1 at these frequencies) plus the
roundings of the steps that follow: 1e-9 m and 1e-6 rad/s bound them with a wide margin, and a
wrong period, a missing term or a state update out of order moves them by millimetres."""
import numpy as np
import pytest

from quad_bringup.closed_loop import fly
from quad_bringup.compiled_loop import fly_compiled
from quad_control.config import ControllerGains
from quad_control.controller import SE3Controller
from quad_model.flat_outputs import TrajectoryEvaluator
from quad_model.state import VehicleState
from quad_sim.simulator import QuadrotorSimulator, SimulatorConfig
from quad_sim.wind import Wind, WindConfig
from quad_world.world import Block, World
from tests.integration.test_closed_loop import (CONTROL_RATE_HZ, FREE_SPACE, MEAM620,
                                                hovering_at)
from tests.quad_control.references import crazyflie_vehicle_and_gains, square_trajectory

CRAZYFLIE, CRAZYFLIE_GAINS = crazyflie_vehicle_and_gains()
LAG_DRAG = SimulatorConfig(physics_rate_hz=1000.0, ground=False, motor_lag=True, drag=True)


class Series:
    """A precomputed wind series with quad_sim.wind.Wind's `advance`, for `fly`."""

    def __init__(self, winds):
        self._winds = iter(winds.tolist())

    def advance(self):
        return tuple(next(self._winds))


def both_flights(params, gains, config, duration, winds=None, world=None):
    evaluator = TrajectoryEvaluator(square_trajectory())
    flights = []
    for compiled_loop in (False, True):
        simulator = QuadrotorSimulator(params, config, world, VehicleState(
            rotor_speeds=[params.hover_rotor_speed] * 4))
        controller = SE3Controller(params, gains)
        if compiled_loop:
            log = fly_compiled(simulator, controller, evaluator, duration, CONTROL_RATE_HZ,
                               winds)
        else:
            log = fly(simulator, controller, evaluator.at, duration, CONTROL_RATE_HZ,
                      None if winds is None else Series(winds))
        flights.append((log, simulator, controller))
    return flights


def assert_same_flight(flights):
    (ours, sim_a, ctl_a), (theirs, sim_b, ctl_b) = flights
    assert ours.crashed == theirs.crashed and len(ours.times) == len(theirs.times)
    np.testing.assert_array_equal(ours.times, theirs.times)
    np.testing.assert_allclose(ours.positions, theirs.positions, rtol=0, atol=1e-9)
    np.testing.assert_allclose(ours.desired_positions, theirs.desired_positions, rtol=0,
                               atol=1e-12)
    np.testing.assert_allclose(ours.orientations, theirs.orientations, rtol=0, atol=1e-9)
    np.testing.assert_allclose(ours.rotor_speed_commands, theirs.rotor_speed_commands,
                               rtol=0, atol=1e-6)
    assert np.array_equal(ours.force_limited, theirs.force_limited)
    assert np.mean(ours.saturated != theirs.saturated) < 0.01  # only at a rotor's limit
    assert sim_a.time_ns == sim_b.time_ns and sim_a.crashed == sim_b.crashed
    assert sim_a.on_ground == sim_b.on_ground
    np.testing.assert_allclose(sim_a.rigid_body, sim_b.rigid_body, rtol=0, atol=1e-9)
    np.testing.assert_allclose(sim_a.rotor_speeds, sim_b.rotor_speeds, rtol=0, atol=1e-6)
    np.testing.assert_allclose(ctl_a.disturbance, ctl_b.disturbance, rtol=0, atol=1e-9)


def test_the_square_is_the_same_flight():
    flights = both_flights(MEAM620, ControllerGains(), FREE_SPACE, 8.5)
    assert_same_flight(flights)
    assert not flights[1][0].crashed and flights[1][0].position_error_max() < 1e-4


def test_with_motor_lag_drag_and_a_gusty_wind_it_is_the_same_flight():
    steps = int(4.0 * CONTROL_RATE_HZ)
    wind = Wind(WindConfig(wind_speed=(1.0, -0.5, 0.0), turbulence=0.5, seed=3),
                1.0 / CONTROL_RATE_HZ, np.random.default_rng(3))
    winds = np.array([wind.advance() for _ in range(steps)])
    flights = both_flights(CRAZYFLIE, CRAZYFLIE_GAINS, LAG_DRAG, 4.0, winds)
    assert_same_flight(flights)
    assert any(flights[1][2].disturbance), 'the integral action did not act'


def test_a_crash_stops_both_at_the_same_period_with_the_same_report():
    """A block across the square's first side: both flights end at the same period, with the
    same crash (time, contact, block)."""
    world = World(bounds=np.array([-1.0, 4.0, -1.0, 6.0, -1.0, 2.0]),
                  blocks=(Block(extents=np.array([1.0, 1.5, -0.5, 0.5, -0.5, 0.5])),))
    flights = both_flights(MEAM620, ControllerGains(), FREE_SPACE, 8.0, world=world)
    assert flights[0][0].crashed and len(flights[0][0].times) < 4000
    assert_same_flight(flights)
    python, compiled = flights[0][1].crash, flights[1][1].crash
    assert python._replace(time=0.0) == compiled._replace(time=0.0)
    assert compiled.time == pytest.approx(python.time, abs=1e-12)


def test_a_crashed_simulator_or_a_wrong_wind_series_is_refused():
    evaluator = TrajectoryEvaluator(square_trajectory())
    simulator = hovering_at((0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match='winds'):
        fly_compiled(simulator, SE3Controller(MEAM620), evaluator, 1.0, winds=np.zeros((3, 3)))
    with pytest.raises(ValueError, match='Python law'):
        fly_compiled(simulator, SE3Controller(MEAM620, compiled=False), evaluator, 1.0)
    world = World(bounds=np.array([-1.0, 1.0, -1.0, 1.0, -1.0, 1.0]))
    simulator = QuadrotorSimulator(MEAM620, FREE_SPACE, world, VehicleState())
    assert simulator.step([0.0] * 4, 1.0).crashed  # a free fall out of the bounds
    with pytest.raises(ValueError, match='crashed'):
        fly_compiled(simulator, SE3Controller(MEAM620), evaluator, 1.0)
