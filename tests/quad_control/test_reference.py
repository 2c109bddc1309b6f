"""Which reference the controller follows: hover, trajectory, hold, replacement at start."""
import math

import numpy as np
import pytest

from quad_control.reference import ControlMode, ReferenceSchedule, heading_of
from quad_model.polynomial import PiecewisePolynomial
from quad_model.rotations import quaternion_from_yaw


def line(start, end, duration, yaw=0.0):
    """A straight constant-speed trajectory (order 1) from start to end."""
    start, end = np.asarray(start, float), np.asarray(end, float)
    coefficients = np.zeros((1, 4, 2))
    coefficients[0, :3, 0] = start
    coefficients[0, :3, 1] = (end - start) / duration
    coefficients[0, 3, 0] = yaw
    return PiecewisePolynomial([duration], coefficients)


STATE = ((1.0, 2.0, 0.5), tuple(quaternion_from_yaw(0.3)))


def test_hovers_at_the_first_position_and_heading_seen():
    schedule = ReferenceSchedule()
    assert schedule.mode == ControlMode.WAITING
    reference = schedule.reference_at(0.0, *STATE)
    assert schedule.mode == ControlMode.HOVERING
    assert reference.position == (1.0, 2.0, 0.5) and reference.yaw == pytest.approx(0.3)
    assert schedule.reference_at(1.0, (5.0, 5.0, 5.0), (0, 0, 0, 1)).position == (1.0, 2.0, 0.5)


def test_trajectory_starts_at_its_stamp_and_is_held_after_its_end():
    schedule = ReferenceSchedule()
    schedule.reference_at(0.0, *STATE)
    schedule.submit(line([0, 0, 1], [2, 0, 1], 2.0, yaw=0.1), start_time=1.0)
    assert schedule.reference_at(0.99, *STATE).position == (1.0, 2.0, 0.5)
    assert schedule.mode == ControlMode.HOVERING and schedule.generation == 0
    reference = schedule.reference_at(2.0, *STATE)
    assert schedule.mode == ControlMode.TRACKING and schedule.generation == 1
    assert reference.position == pytest.approx((1.0, 0.0, 1.0))
    assert reference.velocity == pytest.approx((1.0, 0.0, 0.0))
    held = schedule.reference_at(3.5, *STATE)
    assert schedule.mode == ControlMode.HOLDING
    assert held.position == pytest.approx((2.0, 0.0, 1.0)) and held.yaw == pytest.approx(0.1)
    assert held.velocity == (0.0, 0.0, 0.0)


def test_new_trajectory_replaces_the_old_one_at_its_start():
    schedule = ReferenceSchedule()
    schedule.submit(line([0, 0, 1], [4, 0, 1], 4.0), start_time=0.0)
    schedule.reference_at(0.5, *STATE)
    schedule.submit(line([0, 5, 1], [0, 6, 1], 1.0), start_time=2.0)
    assert schedule.reference_at(1.5, *STATE).position == pytest.approx((1.5, 0.0, 1.0))
    assert schedule.reference_at(2.5, *STATE).position == pytest.approx((0.0, 5.5, 1.0))
    assert schedule.generation == 2
    assert schedule.active.start_time == 2.0 and schedule.active.end_time == 3.0


def test_a_later_start_keeps_the_earlier_trajectory_in_force_until_then():
    # A replan planned from the reference of a pending trajectory at a later switch time: the
    # pending one flies first, then the replan takes over.
    schedule = ReferenceSchedule()
    schedule.submit(line([0, 0, 1], [1, 0, 1], 1.0), start_time=5.0)
    schedule.submit(line([3, 0, 1], [4, 0, 1], 1.0), start_time=5.6)
    assert schedule.reference_at(5.5, *STATE).position == pytest.approx((0.5, 0.0, 1.0))
    assert schedule.reference_at(6.0, *STATE).position == pytest.approx((3.4, 0.0, 1.0))
    assert schedule.generation == 2


def test_an_earlier_or_equal_start_replaces_the_later_pending_ones():
    schedule = ReferenceSchedule()
    schedule.submit(line([0, 0, 1], [1, 0, 1], 1.0), start_time=5.0)
    schedule.submit(line([3, 0, 1], [4, 0, 1], 1.0), start_time=5.0)
    assert schedule.reference_at(5.5, *STATE).position == pytest.approx((3.5, 0.0, 1.0))
    schedule.submit(line([6, 0, 1], [7, 0, 1], 1.0), start_time=4.0)
    assert schedule.reference_at(4.5, *STATE).position == pytest.approx((6.5, 0.0, 1.0))
    assert schedule.reference_at(5.5, *STATE).position == pytest.approx((7.0, 0.0, 1.0))


def test_non_finite_start_is_rejected():
    with pytest.raises(ValueError, match='start time'):
        ReferenceSchedule().submit(line([0, 0, 0], [1, 0, 0], 1.0), math.nan)


def test_heading_of_a_tilted_vehicle():
    yawed = quaternion_from_yaw(-2.0)
    # A 0.4 rad roll about the body x axis does not change the heading of body x.
    roll = np.array([np.sin(0.2), 0.0, 0.0, np.cos(0.2)])
    x1, y1, z1, w1 = yawed
    x2, y2, z2, w2 = roll
    tilted = (w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2, w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
              w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2, w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2)
    assert heading_of(yawed) == pytest.approx(-2.0)
    assert heading_of(tilted) == pytest.approx(-2.0)
