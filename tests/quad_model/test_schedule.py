"""The trajectory schedule every node shares: in force from the start until the next start,
replacement of later starts, removal, late starts, memory bounded."""
import numpy as np
import pytest

from quad_model.schedule import TrajectorySchedule
from tests.quad_control.test_reference import line


def test_each_trajectory_is_in_force_from_its_start_until_the_next_start():
    schedule = TrajectorySchedule()
    assert schedule.in_force(0.0) is None and schedule.reference_at(0.0) is None
    first = schedule.add(line([0, 0, 1], [2, 0, 1], 2.0), 1.0, stamp_ns=1_000_000_000)
    second = schedule.add(line([5, 0, 1], [6, 0, 1], 1.0), 2.5)
    assert schedule.in_force(0.99) is None
    assert schedule.in_force(1.0) is first and schedule.in_force(2.49) is first
    assert schedule.in_force(2.5) is second and schedule.latest is second
    assert schedule.reference_at(2.0).position == pytest.approx((1.0, 0.0, 1.0))
    assert schedule.reference_at(3.0).position == pytest.approx((5.5, 0.0, 1.0))
    held = schedule.reference_at(10.0)
    assert held.position == pytest.approx((6.0, 0.0, 1.0)) and held.velocity == (0.0, 0.0, 0.0)
    assert second.stamp_ns == 2_500_000_000 and first.stamp_ns == 1_000_000_000


def test_a_start_replaces_those_at_or_after_it():
    schedule = TrajectorySchedule()
    schedule.add(line([0, 0, 0], [1, 0, 0], 1.0), 1.0)
    schedule.add(line([0, 1, 0], [1, 1, 0], 1.0), 2.0)
    schedule.add(line([0, 2, 0], [1, 2, 0], 1.0), 3.0)
    replacement = schedule.add(line([0, 3, 0], [1, 3, 0], 1.0), 2.0)
    assert len(schedule) == 2 and schedule.latest is replacement
    assert [e.start_time for e in schedule] == [1.0, 2.0]


def test_a_dropped_trajectory_is_removed_by_its_stamp():
    schedule = TrajectorySchedule()
    first = schedule.add(line([0, 0, 0], [1, 0, 0], 1.0), 1.0)
    schedule.add(line([0, 1, 0], [1, 1, 0], 1.0), 2.0, stamp_ns=2_000_000_001)
    assert not schedule.remove(7) and schedule.remove(2_000_000_001)
    assert schedule.in_force(5.0) is first


def test_a_late_start_moves_a_trajectory_as_adding_it_then_would():
    schedule = TrajectorySchedule()
    first = schedule.add(line([0, 0, 0], [1, 0, 0], 1.0), 1.0, stamp_ns=1)
    assert schedule.move(1, 1.0) and schedule.latest is first, 'the same start: unchanged'
    assert schedule.move(1, 1.5) and not schedule.move(2, 3.0)
    assert schedule.in_force(1.2) is None
    moved = schedule.in_force(1.5)
    assert moved.stamp_ns == 1 and moved.start_time == 1.5 and moved.end_time == 2.5
    assert schedule.reference_at(1.5).position == pytest.approx((0.0, 0.0, 0.0))


def test_forget_before_keeps_what_is_in_force():
    schedule = TrajectorySchedule()
    for k in range(5):
        schedule.add(line([k, 0, 0], [k + 1, 0, 0], 1.0), float(k))
    in_force = schedule.in_force(3.5)
    schedule.forget_before(3.5, keep=1)
    assert [e.start_time for e in schedule] == [2.0, 3.0, 4.0]
    schedule.forget_before(3.5)
    assert [e.start_time for e in schedule] == [3.0, 4.0] and schedule.in_force(3.5) is in_force


def test_a_non_finite_start_is_refused():
    with pytest.raises(ValueError, match='start time'):
        TrajectorySchedule().add(line([0, 0, 0], [1, 0, 0], 1.0), np.nan)
