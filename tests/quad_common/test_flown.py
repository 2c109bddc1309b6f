"""FlownSchedule: /trajectory and /control/status in either order give the controller's
schedule (late starts moved, drops removed); a malformed trajectory changes nothing."""
import pytest
from quad_msgs.msg import ControlStatus, PolynomialTrajectory

from quad_common.flown import FlownSchedule
from quad_common.stamp_messages import nanoseconds_to_stamp
from quad_common.trajectories import TrajectoryMessageError, trajectory_to_msg
from tests.quad_control.test_reference import line

ONE_S = 1_000_000_000


def trajectory(stamp_ns: int) -> PolynomialTrajectory:
    return trajectory_to_msg(line((0.0, 0.0, 1.0), (1.0, 0.0, 1.0), 2.0),
                             nanoseconds_to_stamp(stamp_ns))


def status(accepted_ns=0, start_s=0.0, dropped=0, dropped_ns=0) -> ControlStatus:
    return ControlStatus(accepted_stamp=nanoseconds_to_stamp(accepted_ns),
                         accepted_start_s=start_s, dropped_trajectories=dropped,
                         last_dropped_stamp=nanoseconds_to_stamp(dropped_ns))


def starts(flown: FlownSchedule) -> list:
    return [(entry.stamp_ns, entry.start_time) for entry in flown.schedule]


@pytest.mark.parametrize('status_first', [False, True], ids=['trajectory-first', 'status-first'])
def test_a_late_start_and_a_drop_reach_the_schedule_in_either_order(status_first):
    flown = FlownSchedule()
    messages = [lambda: flown.add(trajectory(ONE_S)),
                lambda: flown.follow(status(ONE_S, 1.25))]
    for deliver in (messages[::-1] if status_first else messages):
        deliver()
    assert starts(flown) == [(ONE_S, 1.25)], 'started on arrival, 0.25 s after its stamp'
    drop = [lambda: flown.add(trajectory(2 * ONE_S)),
            lambda: flown.follow(status(ONE_S, 1.25, dropped=1, dropped_ns=2 * ONE_S))]
    results = [deliver() for deliver in (drop[::-1] if status_first else drop)]
    assert 2 * ONE_S in results
    assert starts(flown) == [(ONE_S, 1.25)]
    assert flown.follow(status(ONE_S, 1.25, dropped=1, dropped_ns=2 * ONE_S)) is None


def test_a_malformed_trajectory_changes_nothing():
    flown = FlownSchedule()
    flown.add(trajectory(ONE_S))
    bad = trajectory(2 * ONE_S)
    bad.x = bad.x[:-1]
    with pytest.raises(TrajectoryMessageError):
        flown.add(bad)
    assert starts(flown) == [(ONE_S, 1.0)]


def test_forgetting_keeps_the_trajectory_a_dropped_late_one_hands_back_to():
    # A trajectory that comes after its stamp is in force on arrival, until the controller's
    # status says it dropped it: the one before it must still be there to go on.
    flown = FlownSchedule()
    flown.add(trajectory(ONE_S))
    flown.add(trajectory(2 * ONE_S))
    flown.forget_before(2.1)
    assert flown.follow(status(ONE_S, 1.0, dropped=1, dropped_ns=2 * ONE_S)) == 2 * ONE_S
    assert flown.schedule.in_force(2.5).stamp_ns == ONE_S
    flown.add(trajectory(3 * ONE_S))
    flown.forget_before(3.5)
    assert starts(flown) == [(ONE_S, 1.0), (3 * ONE_S, 3.0)], 'memory stays bounded'
    flown.add(trajectory(4 * ONE_S))
    flown.forget_before(4.5)
    assert starts(flown) == [(3 * ONE_S, 3.0), (4 * ONE_S, 4.0)]
