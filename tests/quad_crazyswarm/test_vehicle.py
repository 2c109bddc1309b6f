"""The simulated Crazyflie of the server: the firmware's commander, the SE(3) controller and the
Crazyflie dynamics in one loop. It rests on the ground until told, takes off, holds, goes to,
flies an uploaded trajectory, lands and stops; an emergency stop cuts the motors for good."""
import numpy as np
import pytest

from quad_crazyflie.commander import SetpointSource, streaming_point
from quad_crazyflie.memory import Poly4dPieces
from quad_crazyswarm.config import Robot
from quad_crazyswarm.vehicle import Swarm

# [m] the largest distance between the vehicle and the commander's setpoint while it flies the
# firmware's rest-to-rest plans (takeoff 1 m in 2.5 s, go_to 1 m in 2 s): measured 8.6 mm on
# takeoff (the 72 ms motor lag of the crazyflie preset and the 100 Hz setpoint held over five
# control periods), allowed twice that.
PLAN_TRACKING_M = 0.02
# [m] the vehicle at rest: within this of its hover point once the plan has ended for 1 s.
HOVER_M = 0.005


def robot(name='cf1', position=(0.0, 0.0, 0.0)):
    return Robot(name, 'radio://0/80/2M/E7E7E7E701', position, 'cf21', 'world', {})


def errors_between(vehicle, start_s, end_s):
    samples = [s for s in vehicle.history if start_s <= s.time_s < end_s
               and s.source is not SetpointSource.MOTORS_OFF]
    return np.array([np.linalg.norm(np.subtract(s.position, s.setpoint)) for s in samples])


@pytest.fixture(scope='module')
def flight():
    """Rest 0.5 s, take off to 1 m in 2.5 s, hold 1 s, go 1 m along x in 2 s, hold 1 s, land
    in 2.5 s and rest."""
    swarm = Swarm([robot(position=(0.5, -0.5, 0.0))])
    vehicle = swarm.vehicles['cf1']
    swarm.advance_to(0.5)
    resting = vehicle.source, tuple(vehicle.simulator.rigid_body[0:3])
    vehicle.commander.takeoff(1.0, 2.5, swarm.time_s)
    vehicle.refresh()
    swarm.advance_to(4.0)
    hover = np.array(vehicle.simulator.rigid_body[0:3])
    vehicle.commander.go_to((1.0, 0.0, 0.0), 0.0, 2.0, swarm.time_s, relative=True)
    vehicle.refresh()
    swarm.advance_to(7.0)
    moved = np.array(vehicle.simulator.rigid_body[0:3])
    vehicle.commander.land(0.04, 2.5, swarm.time_s)
    vehicle.refresh()
    swarm.advance_to(10.5)
    return swarm, vehicle, resting, hover, moved


def test_it_rests_on_the_ground_with_the_motors_off_until_told(flight):
    _, _, (source, position), _, _ = flight
    assert source is SetpointSource.MOTORS_OFF
    assert position == (0.5, -0.5, 0.0)


def test_it_takes_off_goes_to_and_lands_on_the_setpoint(flight):
    swarm, vehicle, _, hover, moved = flight
    np.testing.assert_allclose(hover, (0.5, -0.5, 1.0), atol=HOVER_M)
    np.testing.assert_allclose(moved, (1.5, -0.5, 1.0), atol=HOVER_M)
    assert errors_between(vehicle, 0.5, 10.5).max() <= PLAN_TRACKING_M
    body = vehicle.simulator.rigid_body
    assert vehicle.source is SetpointSource.MOTORS_OFF and vehicle.simulator.on_ground
    np.testing.assert_allclose(body[0:2], (1.5, -0.5), atol=HOVER_M)
    assert not vehicle.flying


def test_an_uploaded_trajectory_flies_relative_to_the_hover_point():
    swarm = Swarm([robot()])
    vehicle = swarm.vehicles['cf1']
    vehicle.commander.takeoff(0.5, 2.0, swarm.time_s)
    swarm.advance_to(3.0)
    # one piece: 0.5 m along y in 2 s, rest to rest (the 7th-order smoothstep)
    tau = 2.0
    y = np.zeros(8)
    y[4], y[5], y[6], y[7] = 35 * 0.5 / tau ** 4, -84 * 0.5 / tau ** 5, 70 * 0.5 / tau ** 6, \
        -20 * 0.5 / tau ** 7
    coefficients = np.zeros((1, 4, 8))
    coefficients[0, 1] = y
    vehicle.commander.upload_trajectory(0, 0, Poly4dPieces([tau], coefficients))
    vehicle.commander.start_trajectory(0, swarm.time_s, relative=True)
    vehicle.refresh()
    swarm.advance_to(6.0)
    np.testing.assert_allclose(vehicle.simulator.rigid_body[0:3], (0.0, 0.5, 0.5), atol=HOVER_M)
    assert errors_between(vehicle, 3.0, 6.0).max() <= PLAN_TRACKING_M


def test_an_emergency_stop_cuts_the_motors_for_good():
    swarm = Swarm([robot()])
    vehicle = swarm.vehicles['cf1']
    vehicle.commander.takeoff(1.0, 2.0, swarm.time_s)
    swarm.advance_to(2.5)
    vehicle.emergency()
    vehicle.commander.stream(streaming_point((0.0, 0.0, 1.0)))
    swarm.advance_to(4.0)
    assert vehicle.source is SetpointSource.MOTORS_OFF and vehicle.simulator.on_ground


def test_a_streamed_setpoint_takes_over():
    swarm = Swarm([robot()])
    vehicle = swarm.vehicles['cf1']
    vehicle.commander.stream(streaming_point((0.2, 0.0, 0.6)))
    vehicle.refresh()
    swarm.advance_to(4.0)
    assert vehicle.source is SetpointSource.STREAMING
    np.testing.assert_allclose(vehicle.simulator.rigid_body[0:3], (0.2, 0.0, 0.6), atol=HOVER_M)
