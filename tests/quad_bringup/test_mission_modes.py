"""How a mission is paced: lock-step by default, real time when a person watches (--foxglove)
or picks the goal (--wait-for-goal), --lock-step and --realtime overriding; bad options named."""
import pytest

from quad_bringup.mission.fly import mission_of, parse_arguments
from quad_bringup.mission.mission import MissionError, mission_parameters
from quad_common import names
from quad_tools.foxglove_view import DEFAULT_PORT


def mission(tmp_path, argv):
    return mission_of(parse_arguments(['--out', str(tmp_path), *argv]))


@pytest.mark.parametrize('argv, factor, port', [
    ([], None, None),
    (['--foxglove'], 1.0, DEFAULT_PORT),
    (['--foxglove', '9000'], 1.0, 9000),
    (['--wait-for-goal'], 1.0, None),
    (['--foxglove', '--lock-step'], None, DEFAULT_PORT),
    (['--wait-for-goal', '--lock-step'], None, None),
    (['--foxglove', '--realtime', '2'], 2.0, DEFAULT_PORT),
])
def test_a_watched_flight_runs_in_real_time_unless_told(tmp_path, argv, factor, port):
    flight = mission(tmp_path, argv)
    assert (flight.real_time_factor, flight.foxglove_port) == (factor, port)
    sim = mission_parameters(flight)[names.SIM_NODE]['ros__parameters']
    assert sim.get('mode', 'lock_step') == ('lock_step' if factor is None else 'real_time')


@pytest.mark.parametrize('argv, words', [
    (['--lock-step', '--realtime'], 'either --lock-step or --realtime'),
    (['--foxglove', '70000'], '--foxglove port must be 0..65535'),
])
def test_contradictory_or_bad_view_options_are_refused(tmp_path, argv, words):
    with pytest.raises(MissionError, match=words):
        mission(tmp_path, argv)
