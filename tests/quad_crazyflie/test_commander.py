"""The high-level commander core against the firmware's semantics (planner.c,
crtp_commander_high_level.c, commander.c) and its own pptraj.c (compiled in firmware.py).

Tolerances: the planner's coefficients and an uploaded trajectory's positions are the same
float32 operations as the firmware's and must be bit-identical; where a test checks a physical
property of a plan (the target reached, rest at the ends), Horner's float32 evaluation errs by
a few float32 epsilons of sum_k |c_k| T^k, which for the firmware's rest-to-rest piece is
(1 + 35 + 84 + 70 + 20) = 210 times the distance travelled: 4 epsilons for travels up to 3 m
(or rad) give 3e-4, still far below a wrong plan's error (centimetres)."""
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from quad_crazyflie.commander import (CommandRefused, EstimatedState, HighLevelCommander,
                                      PlannerState, SetpointSource, streaming_point)
from quad_crazyflie.memory import Poly4dPieces
from quad_crazyflie.planner import plan_7th_order_no_jerk
from tests.quad_crazyflie.firmware import firmware_eval, firmware_plan
from tests.quad_crazyflie.test_pptraj import random_pieces

F32_EPS = float(np.finfo(np.float32).eps)
POSITION_TOLERANCE = 4 * F32_EPS * 210 * 3.0   # [m] or [rad]: 3e-4
VELOCITY_TOLERANCE = 1e-3   # [m/s]: the same bound over durations >= 1 s, times 7/T
GROUND = EstimatedState(np.array([0.5, -0.25, 0.0]), np.zeros(3), 0.3)


def at(commander, t, estimate=GROUND):
    return commander.step(t, estimate)


@pytest.mark.parametrize('seed', range(6))
def test_the_planned_piece_is_the_firmwares_bit_for_bit(seed):
    rng = np.random.default_rng(seed)
    duration = float(rng.uniform(0.5, 5.0))
    values = [rng.normal(size=3), rng.normal(), rng.normal(size=3), rng.normal(),
              rng.normal(size=3), rng.normal(size=3), rng.normal(), rng.normal(size=3),
              rng.normal(), rng.normal(size=3)]
    ours = plan_7th_order_no_jerk(duration, *values)
    theirs = Poly4dPieces.from_bytes(firmware_plan(duration, *values))
    np.testing.assert_array_equal(ours.coefficients, theirs.coefficients)
    assert ours.durations[0] == theirs.durations[0]


def test_takeoff_rises_at_rest_to_the_height_then_holds():
    commander = HighLevelCommander()
    assert at(commander, 0.0).source is SetpointSource.MOTORS_OFF
    commander.takeoff(1.0, 2.0, time_s=10.0)
    start, end, later = at(commander, 10.0), at(commander, 12.0), at(commander, 20.0)
    assert start.source is SetpointSource.HIGH_LEVEL
    np.testing.assert_allclose(start.point.position, GROUND.position, atol=POSITION_TOLERANCE)
    np.testing.assert_allclose(end.point.position, [0.5, -0.25, 1.0], atol=POSITION_TOLERANCE)
    for point in (start.point, end.point, later.point):
        np.testing.assert_allclose(point.velocity, 0.0, atol=VELOCITY_TOLERANCE)
        assert point.yaw == pytest.approx(0.3, abs=POSITION_TOLERANCE)   # keeps the current yaw
    np.testing.assert_array_equal(later.point.position, at(commander, 30.0).point.position)
    middle = at(commander, 11.0).point
    assert middle.velocity[2] > 0.5
    assert middle.position[2] == pytest.approx(0.5, abs=POSITION_TOLERANCE)
    with pytest.raises(CommandRefused, match='only from idle'):
        commander.takeoff(1.5, 1.0, time_s=21.0)


def test_land_descends_then_goes_idle_and_cuts_the_motors():
    commander = HighLevelCommander()
    commander.takeoff(1.0, 2.0, time_s=0.0)
    at(commander, 3.0)
    commander.land(0.05, 2.5, time_s=3.0)
    assert commander.state is PlannerState.LANDING
    with pytest.raises(CommandRefused, match='already landing'):
        commander.land(0.0, 1.0, time_s=3.5)
    np.testing.assert_allclose(at(commander, 5.499).point.position[2], 0.05,
                               atol=POSITION_TOLERANCE)
    # the step that finds the landing finished (at its end) goes idle and, as
    # crtpCommanderHighLevelGetSetpoint does, gives the null setpoint at once
    assert at(commander, 5.5).source is SetpointSource.MOTORS_OFF
    assert commander.state is PlannerState.IDLE


def test_go_to_absolute_and_relative_with_the_shorter_turn():
    commander = HighLevelCommander()
    commander.takeoff(1.0, 1.0, time_s=0.0)
    at(commander, 1.5)
    commander.go_to([2.0, 1.0, 1.5], 3.0, 2.0, time_s=1.5)
    end = at(commander, 3.5).point
    np.testing.assert_allclose(end.position, [2.0, 1.0, 1.5], atol=POSITION_TOLERANCE)
    assert end.yaw == pytest.approx(3.0, abs=POSITION_TOLERANCE)
    at(commander, 4.0)
    # relative: added to the current setpoint; from 3.0 rad to 3.0 + 0.5 the short way is +0.5
    commander.go_to([-1.0, 0.0, -0.5], 0.5, 1.0, time_s=4.0, relative=True)
    end = at(commander, 5.0).point
    np.testing.assert_allclose(end.position, [1.0, 1.0, 1.0], atol=POSITION_TOLERANCE)
    assert end.yaw == pytest.approx(3.5, abs=POSITION_TOLERANCE)  # past pi, not through 0
    assert at(commander, 4.5).point.yaw > 3.0


def test_go_to_while_moving_starts_from_the_current_velocity_and_acceleration():
    commander = HighLevelCommander()
    commander.takeoff(1.0, 1.0, time_s=0.0)
    at(commander, 1.0)
    commander.go_to([3.0, 0.0, 1.0], 0.0, 3.0, time_s=1.0)
    before = at(commander, 2.0).point
    commander.go_to([0.0, 2.0, 1.0], 0.0, 3.0, time_s=2.0)
    after = at(commander, 2.0).point
    np.testing.assert_array_equal(after.position, before.position)
    np.testing.assert_allclose(after.velocity, before.velocity, atol=VELOCITY_TOLERANCE)
    np.testing.assert_allclose(after.acceleration, before.acceleration, atol=1e-3)
    assert np.linalg.norm(before.velocity) > 0.5


def test_go_to_when_idle_starts_from_the_state_estimate():
    commander = HighLevelCommander()
    at(commander, 0.0, EstimatedState(np.array([1.0, 2.0, 0.5]), np.zeros(3), 0.0))
    commander.go_to([1.0, 2.0, 1.0], 0.0, 1.0, time_s=0.0)
    np.testing.assert_allclose(at(commander, 0.0).point.position, [1.0, 2.0, 0.5],
                               atol=POSITION_TOLERANCE)


def flying_at(position, yaw=0.0, time_s=0.0):
    """A commander hovering at `position` (taken off from there on the ground)."""
    commander = HighLevelCommander()
    ground = EstimatedState(np.array([position[0], position[1], 0.0]), np.zeros(3), yaw)
    commander.step(time_s, ground)
    commander.takeoff(position[2], 1.0, time_s=time_s)
    commander.step(time_s + 2.0, ground)
    return commander


@pytest.mark.parametrize('timescale, reversed_', [(1.0, False), (2.0, False), (0.5, True)])
def test_an_uploaded_trajectory_runs_as_pptraj_c_runs_it(timescale, reversed_):
    pieces = random_pieces(21, 5)
    commander = flying_at([0.0, 0.0, 1.0])
    commander.upload_trajectory(3, 2, pieces)
    commander.start_trajectory(3, time_s=5.0, timescale=timescale, reversed=reversed_)
    total = float(np.sum(pieces.durations)) * timescale
    times = (5.0 + np.linspace(0.0, total + 1.0, 60)).astype(np.float32)
    firmware = firmware_eval(pieces.to_bytes(), times, start_time=5.0, timescale=timescale,
                             reversed_=reversed_)
    ours = np.array([at(commander, t).point.position for t in times])
    np.testing.assert_array_equal(ours, firmware[:, :3])
    end = at(commander, 5.0 + total + 10.0).point   # held after the end, at rest
    np.testing.assert_array_equal(end.position, firmware[-1, :3])
    np.testing.assert_array_equal(end.velocity, 0.0)


def test_a_relative_trajectory_starts_at_the_current_setpoint():
    pieces = random_pieces(22, 4)
    commander = flying_at([1.0, -2.0, 1.2])
    hover = commander.last_setpoint.position.copy()
    commander.upload_trajectory(0, 0, pieces)
    commander.start_trajectory(0, time_s=3.0, relative=True)
    first = at(commander, 3.0).point.position
    np.testing.assert_allclose(first, hover, atol=POSITION_TOLERANCE)
    shift = hover + -pieces.coefficients[0, :3, 0]     # plan_start_trajectory's shift
    times = np.linspace(3.0, 9.0, 40).astype(np.float32)
    firmware = firmware_eval(pieces.to_bytes(), times, start_time=3.0, shift=tuple(shift))
    np.testing.assert_array_equal(np.array([at(commander, t).point.position for t in times]),
                                  firmware[:, :3])


def test_the_memory_limits_are_enforced():
    commander = HighLevelCommander()
    commander.upload_trajectory(0, 0, random_pieces(1, 31))
    with pytest.raises(CommandRefused, match='31 pieces'):
        commander.upload_trajectory(1, 0, random_pieces(2, 32))
    with pytest.raises(CommandRefused, match='do not fit'):
        commander.upload_trajectory(1, 30, random_pieces(3, 2))
    with pytest.raises(CommandRefused, match='past the 4096-byte memory'):
        commander.write_memory(4000, b'\0' * 97)
    with pytest.raises(CommandRefused, match='past the Crazyflie'):
        commander.define_trajectory(2, 4096 - 132 + 4, 1)
    with pytest.raises(CommandRefused, match='id 31'):
        commander.define_trajectory(31, 0, 1)
    with pytest.raises(CommandRefused, match='trajectory 7 is not defined'):
        commander.start_trajectory(7, time_s=0.0)


def test_streaming_takes_over_until_notify_setpoints_stop():
    commander = flying_at([0.0, 0.0, 1.0])
    commander.stream(streaming_point([0.2, 0.1, 1.1], yaw=0.2))
    hovering = EstimatedState(np.array([0.2, 0.1, 1.1]), np.zeros(3), 0.2)
    setpoint = at(commander, 3.0, hovering)
    assert setpoint.source is SetpointSource.STREAMING
    np.testing.assert_allclose(setpoint.point.position, [0.2, 0.1, 1.1], atol=1e-7)
    assert commander.state is PlannerState.IDLE   # a streaming setpoint stops the planner
    commander.notify_setpoints_stop(hovering)
    # as on the vehicle: the high-level commander is in charge again, idle, until a command
    assert at(commander, 3.01, hovering).source is SetpointSource.MOTORS_OFF
    commander.land(0.0, 2.0, time_s=3.02)
    np.testing.assert_allclose(at(commander, 3.02, hovering).point.position, [0.2, 0.1, 1.1],
                               atol=POSITION_TOLERANCE)


def test_group_masks_address_only_their_groups():
    commander = HighLevelCommander(group_mask=0b010)
    commander.takeoff(1.0, 1.0, time_s=0.0, group_mask=0b001)
    assert commander.state is PlannerState.IDLE
    commander.takeoff(1.0, 1.0, time_s=0.0, group_mask=0b110)
    assert commander.state is PlannerState.FLYING


@pytest.mark.parametrize('call, reason', [
    (lambda c: c.takeoff(1.0, 0.0, time_s=0.0), 'duration_s must be a finite number > 0'),
    (lambda c: c.go_to([0, 0, float('nan')], 0.0, 1.0, time_s=0.0), 'position must be 3'),
    (lambda c: c.start_trajectory(0, time_s=0.0, timescale=-1.0), 'timescale'),
])
def test_bad_commands_are_refused_naming_what_is_wrong(call, reason):
    commander = HighLevelCommander()
    commander.upload_trajectory(0, 0, random_pieces(5, 2))
    with pytest.raises(CommandRefused, match=reason):
        call(commander)


def test_relative_yaw_turns_the_trajectory_about_the_origin_as_the_firmware_does():
    from tests.quad_crazyflie.test_pptraj import F32_EPS, TRIG_ULPS
    pieces = random_pieces(23, 3)
    commander = flying_at([0.5, 0.5, 1.0], yaw=1.0)
    hover, hover_yaw = commander.last_setpoint.position.copy(), commander.last_setpoint.yaw
    commander.upload_trajectory(0, 0, pieces)
    commander.start_trajectory(0, time_s=3.0, relative=True, relative_yaw=True)
    first_yaw = float(pieces.coefficients[0, 3, 0])
    turn = float(np.angle(np.exp(1j * (float(hover_yaw) - first_yaw))))   # shortest turn
    shift = tuple(hover + -pieces.coefficients[0, :3, 0])
    times = np.linspace(3.0, 7.0, 30).astype(np.float32)
    firmware = firmware_eval(pieces.to_bytes(), times, start_time=3.0, shift=shift,
                             shift_yaw=turn)
    ours = np.array([at(commander, t).point.position for t in times])
    # sinf/cosf of the turn may differ by an ulp between glibc and numpy (test_pptraj.py)
    np.testing.assert_allclose(ours, firmware[:, :3], rtol=0,
                               atol=TRIG_ULPS * F32_EPS * max(1.0, np.abs(firmware).max()))
    yaws = np.array([at(commander, t).point.yaw for t in times])
    np.testing.assert_allclose(yaws, firmware[:, 15], rtol=0, atol=TRIG_ULPS * F32_EPS * 4)


@settings(max_examples=40, deadline=None)
@given(target=st.lists(st.floats(-1.5, 1.5), min_size=3, max_size=3),
       yaw=st.floats(-6.0, 6.0), duration=st.floats(1.0, 5.0))
def test_go_to_arrives_at_rest_at_the_target_turning_at_most_half_a_turn(target, yaw,
                                                                         duration):
    commander = flying_at([0.0, 0.0, 1.0], yaw=2.5)
    commander.go_to(target, yaw, duration, time_s=3.0)
    end = at(commander, 3.0 + duration).point
    np.testing.assert_allclose(end.position, target, atol=POSITION_TOLERANCE)
    np.testing.assert_allclose(end.velocity, 0.0, atol=VELOCITY_TOLERANCE)
    turned = float(end.yaw) - 2.5
    assert abs(turned) <= np.pi + 1e-5
    assert np.cos(float(end.yaw) - yaw) == pytest.approx(1.0, abs=1e-6)


def test_the_estimate_of_a_vehicle_state_is_its_position_velocity_and_heading():
    from quad_model.rotations import quaternion_from_yaw
    from quad_model.state import VehicleState
    state = VehicleState(position=[1.0, 2.0, 0.5], velocity=[0.1, 0.0, 0.0],
                         orientation=quaternion_from_yaw(2.0))
    estimate = EstimatedState.of(state)
    np.testing.assert_array_equal(estimate.position, state.position)
    np.testing.assert_array_equal(estimate.velocity, state.velocity)
    assert estimate.yaw == pytest.approx(2.0, abs=1e-12)
