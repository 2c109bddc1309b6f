"""A swarm's mission without a graph: a world with vehicles is checked before anything starts
(its nodes, control mode, parameters, events per vehicle and Foxglove layout), its progress is
every vehicle's, and its report adds the swarm's figures to each vehicle's record."""
# Tolerances: the separation figures are computed in float64 from positions given to 1e-12 m:
# the normalised distances match to 1e-9.
import json

import numpy as np
import pytest

from quad_bringup.mission.flight_log import GoalRecord, Outcome
from quad_bringup.mission.mission import (ONBOARD, MissionError, build_mission,
                                          mission_parameters)
from quad_bringup.mission.progress import MissionProgress, Phase
from quad_bringup.mission.report import FlightRecord, FlownSpan, StreamSamples
from quad_bringup.mission.swarm_progress import SwarmProgress
from quad_bringup.mission.swarm_report import (SwarmRecord, build_swarm_report,
                                               separation_timeline, write_swarm_plots)
from quad_bringup.view.foxglove_layout import layout_topics, panel_ids, swarm_layout
from quad_common import names
from quad_deconfliction.motion import hover_trajectory
from quad_model.polynomial import PiecewisePolynomial
from quad_model.separation import SeparationModel
from quad_world.world import load_world

SWARM = 'swarm4'
VEHICLES = ('cf1', 'cf2', 'cf3', 'cf4')


def test_a_world_with_vehicles_is_a_swarm_flown_onboard_by_default(tmp_path):
    mission = build_mission(SWARM, out_dir=tmp_path / 'a')
    assert mission.swarm and mission.vehicle_names == VEHICLES
    assert mission.control == ONBOARD
    assert mission.node_names == (names.PLANNER_NODE, names.TRAJECTORY_NODE, names.SIM_NODE)
    sim = mission_parameters(mission)[names.SIM_NODE]['ros__parameters']
    assert sim['position_gain'] == [16.0, 16.0, 30.0]  # the controller's gains, run on board
    assert mission.restart_limit == 0  # a swarm's node that dies ends the flight
    offboard = build_mission(SWARM, out_dir=tmp_path / 'b', control='offboard')
    assert offboard.node_names == (names.PLANNER_NODE, names.TRAJECTORY_NODE,
                                   names.CONTROLLER_NODE, names.SIM_NODE)
    parameters = {node: section['ros__parameters']
                  for node, section in mission_parameters(offboard).items()}
    assert parameters[names.TRAJECTORY_NODE]['vehicles'] == list(VEHICLES)
    assert parameters[names.CONTROLLER_NODE]['vehicles'] == list(VEHICLES)
    assert 'initial_position' not in parameters[names.SIM_NODE]  # the world's starts
    assert 'vehicles' not in parameters[names.PLANNER_NODE]      # it reads the world
    one = build_mission('default', out_dir=tmp_path / 'c')
    assert not one.swarm and one.vehicle_names == (None,) and one.control == 'offboard'


@pytest.mark.parametrize('options, words', [
    (dict(start=(1.0, 1.0, 1.0)), '--start'),
    (dict(goals=[(1.0, 1.0, 1.0)]), '--goal'),
    (dict(control='radio'), '--control must be one of'),
])
def test_a_swarm_takes_its_starts_and_goals_from_its_world(tmp_path, options, words):
    with pytest.raises(MissionError, match=words):
        build_mission(SWARM, out_dir=tmp_path, **options)


def test_onboard_control_needs_a_world_with_vehicles(tmp_path):
    with pytest.raises(MissionError, match='onboard control is for a world with "vehicles"'):
        build_mission('default', out_dir=tmp_path, control='onboard')


def test_a_vehicle_without_a_goal_is_refused_naming_it(tmp_path):
    world = load_world(SWARM).to_dict()
    del world['vehicles'][2]['goals']
    path = tmp_path / 'world.json'
    path.write_text(json.dumps(world))
    with pytest.raises(MissionError, match=r'vehicles\[2\] \(cf3\) has no goal'):
        build_mission(str(path), out_dir=tmp_path / 'out')


def test_a_swarm_flies_one_kind_of_vehicle(tmp_path):
    world = load_world(SWARM).to_dict()
    for item in world['vehicles']:
        item['vehicle'] = 'crazyflie'
    path = tmp_path / 'world.json'
    path.write_text(json.dumps(world))
    same = build_mission(str(path), out_dir=tmp_path / 'a')
    assert same.vehicle.name == 'crazyflie' and same.vehicle_spec == 'crazyflie'
    world['vehicles'][1]['vehicle'] = 'meam620'
    path.write_text(json.dumps(world))
    with pytest.raises(MissionError, match='a vehicle of its own kind'):
        build_mission(str(path), out_dir=tmp_path / 'b')


def test_events_go_to_their_vehicle_and_world_updates_once(tmp_path):
    world = load_world(SWARM).to_dict()
    world['events'] = [{'time': 1.0, 'vehicle': 'cf2', 'goal': [5.5, 3.0, 1.0]},
                       {'time': 2.0, 'add_blocks': [{'extents': [0, 0.2, 0, 0.2, 0, 0.2],
                                                     'name': 'crate'}]}]
    path = tmp_path / 'world.json'
    path.write_text(json.dumps(world))
    mission = build_mission(str(path), out_dir=tmp_path / 'out')
    published = {vehicle: [e.index for e in mission.events_of(vehicle)] for vehicle in VEHICLES}
    # cf1 (the first vehicle) publishes the world updates for the whole graph.
    assert published == {'cf1': [1], 'cf2': [0], 'cf3': [], 'cf4': []}


def test_the_swarm_layout_shows_every_vehicle():
    layout = swarm_layout(VEHICLES)
    assert sorted(panel_ids(layout['layout'])) == sorted(layout['configById'])
    topics = layout_topics(layout)
    for vehicle in VEHICLES:
        assert {names.vehicle_topic(vehicle, t) for t in (
            names.PLANNED_PATH, names.TRAJECTORY_PATH, names.ODOM)} <= topics
    assert not {names.PLANNED_PATH, names.ODOM} & topics  # no one-vehicle topic left


def _goal(outcome, reached_ns=None):
    record = GoalRecord(np.zeros(3), 'mission', 0, 0.0)
    record.outcome, record.reached_ns = outcome, reached_ns
    return record


def test_the_swarm_fails_on_its_first_failed_vehicle_and_succeeds_on_all():
    vehicles = {name: MissionProgress() for name in ('cf1', 'cf2', 'cf3')}
    swarm = SwarmProgress(vehicles)
    for progress in vehicles.values():
        progress.phase = Phase.FLYING
    vehicles['cf1'].phase = Phase.SUCCEEDED
    assert swarm.phase is Phase.FLYING and not swarm.finished and swarm.reached() == ['cf1']
    vehicles['cf2'].phase = Phase.SETTLING
    vehicles['cf3'].fail('the vehicle crashed: it hit cf2')
    assert swarm.phase is Phase.FAILED and swarm.failed_vehicle == 'cf3'
    assert swarm.failure == 'cf3: the vehicle crashed: it hit cf2'
    done = SwarmProgress({name: MissionProgress() for name in ('cf1', 'cf2')})
    for progress in done.vehicles.values():
        progress.phase = Phase.SUCCEEDED
    assert done.phase is Phase.SUCCEEDED and done.finished


def test_slowest_is_the_vehicle_farthest_from_its_goal():
    vehicles = {name: MissionProgress() for name in ('cf1', 'cf2')}
    for progress in vehicles.values():
        progress.goals = [_goal(Outcome.FLYING)]
        progress.current = progress.goals[0]
        progress.phase = Phase.FLYING
    swarm = SwarmProgress(vehicles)
    assert swarm.remaining({'cf1': 0.5, 'cf2': 2.0}) == ('cf2', 1, 1, 2.0)


def _track(positions, period_ns=2_000_000, start_ns=1_000_000_000):
    positions = np.asarray(positions, dtype=float)
    stamps = start_ns + period_ns * np.arange(len(positions), dtype=np.int64)
    return StreamSamples(stamps, positions, np.zeros_like(positions))


def test_separation_timeline_finds_the_closest_pair_and_when():
    model = SeparationModel()
    steps = 1001
    t = np.linspace(0.0, 1.0, steps)
    # cf1 and cf2 cross 0.15 m apart vertically at t = 0.5 (0.5 of the 0.3 m radius); cf3 far.
    cf1 = np.stack([t, np.zeros(steps), np.ones(steps)], 1)
    cf2 = np.stack([1.0 - t, np.zeros(steps), np.full(steps, 1.15)], 1)
    cf3 = np.stack([t, np.full(steps, 3.0), np.ones(steps)], 1)
    timeline = separation_timeline([_track(cf1), _track(cf2), _track(cf3)], model)
    # judged at 100 Hz of sim time at most: every fifth 500 Hz sample
    assert len(timeline.stamps_ns) == (steps - 1) // 5 + 1
    index = int(np.argmin(timeline.distances))
    assert timeline.pairs[index].tolist() == [0, 1]
    assert timeline.distances[index] == pytest.approx(0.15 / 0.3, abs=1e-9)
    assert timeline.stamps_ns[index] == 1_000_000_000 + 500 * 2_000_000


def _record(name, positions, reached_s):
    track = _track(positions)
    goal = {'position': list(positions[-1]), 'source': 'mission', 'sent_time_s': 1.0,
            'outcome': 'reached', 'reason': '', 'reached_time_s': reached_s}
    return FlightRecord(world=load_world(SWARM), world_file='swarm4.json', vehicle='meam620',
                        start=np.asarray(positions[0]), goal=np.asarray(positions[-1]),
                        mode='in-process, lock-step', odom=track, goals=[goal],
                        first_goal_ns=1_000_000_000, end_ns=int(track.stamps_ns[-1]),
                        reached_goal=True)


def test_the_swarm_report_keeps_the_top_level_figures_and_adds_the_swarm(tmp_path):
    line = np.linspace(0.5, 2.5, 200)
    records = {'cf1': _record('cf1', np.stack([line, np.full(200, 0.5), np.ones(200)], 1), 3.0),
               'cf2': _record('cf2', np.stack([line, np.full(200, 1.5), np.ones(200)], 1), 4.5)}
    record = SwarmRecord(records, 'onboard', reached_goal=True, first_goal_ns=1_000_000_000,
                         end_ns=int(records['cf1'].odom.stamps_ns[-1]), flight_wall_time_s=0.2)
    report = build_swarm_report(record)
    for key in ('reached_goal', 'failure', 'flight_sim_time_s', 'flight_wall_time_s',
                'real_time_factor', 'mode', 'world'):
        assert key in report
    assert report['real_time_factor'] == pytest.approx(report['flight_sim_time_s'] / 0.2)
    swarm = report['swarm']
    assert swarm['reached'] == 2 and swarm['makespan_s'] == pytest.approx(3.5)
    assert swarm['min_separation']['pair'] == ['cf1', 'cf2']
    assert swarm['min_separation']['normalised_distance'] == pytest.approx(1.0 / 0.12, abs=1e-6)
    assert not swarm['min_separation']['conflict']
    assert set(report['vehicles']) == {'cf1', 'cf2'}
    assert report['vehicles']['cf2']['goals'][0]['reached_time_s'] == 4.5
    written = write_swarm_plots(record, tmp_path)
    assert [p.name for p in written] == ['flight_3d.png', 'separation.png']
    assert all(p.stat().st_size > 0 for p in written)


def test_a_swarm_is_deconflicted_with_its_worlds_separation_unless_told_not(tmp_path):
    world = load_world(SWARM).to_dict() | {'separation': {'radius_xy': 0.2, 'radius_z': 0.4}}
    path = tmp_path / 'world.json'
    path.write_text(json.dumps(world))
    trajectory = mission_parameters(build_mission(str(path), out_dir=tmp_path / 'a'))[
        names.TRAJECTORY_NODE]['ros__parameters']
    assert (trajectory['deconfliction'], trajectory['separation_radius_xy'],
            trajectory['separation_radius_z']) == (True, 0.2, 0.4)
    free = build_mission(SWARM, out_dir=tmp_path / 'b', deconfliction=False)
    assert mission_parameters(free)[names.TRAJECTORY_NODE]['ros__parameters'][
        'deconfliction'] is False
    one = mission_parameters(build_mission('default', out_dir=tmp_path / 'c'))
    assert 'deconfliction' not in one[names.TRAJECTORY_NODE]['ros__parameters']


def test_a_deconflicted_swarm_needs_every_vehicles_own_first_goal(tmp_path):
    world = load_world(SWARM).to_dict()
    del world['vehicles'][1]['goals']
    world['events'] = [{'time': 1.0, 'vehicle': 'cf2', 'goal': [5.5, 3.0, 1.0]}]
    path = tmp_path / 'world.json'
    path.write_text(json.dumps(world))
    with pytest.raises(MissionError, match=r'vehicles\[1\] \(cf2\) has no goal of its own.*'
                       '--no-deconfliction'):
        build_mission(str(path), out_dir=tmp_path / 'a')
    assert build_mission(str(path), out_dir=tmp_path / 'b', deconfliction=False).swarm


def test_the_planned_closest_approach_is_the_references_in_force():
    line = np.linspace(0.5, 2.5, 200)
    records = {'cf1': _record('cf1', np.stack([line, np.full(200, 0.5), np.ones(200)], 1), 3.0),
               'cf2': _record('cf2', np.stack([line, np.full(200, 1.5), np.ones(200)], 1), 4.5)}
    # cf1 flies x 0 -> 2 m at y = 0 in 2 s from t = 1 s; cf2 hovers at (1, 0.06, 1): cf1 passes
    # 0.06 m beside it at t = 2 s, half the 0.12 m radius.
    straight = np.zeros((1, 3, 8))
    straight[0, :, 0], straight[0, 0, 1] = (0.0, 0.0, 1.0), 1.0
    records['cf1'].flown = [FlownSpan(PiecewisePolynomial(np.array([2.0]), straight), 1.0,
                                      np.inf, 1_000_000_000)]
    records['cf2'].flown = [FlownSpan(hover_trajectory((1.0, 0.06, 1.0)), 1.0, np.inf,
                                      1_000_000_000)]
    record = SwarmRecord(records, 'onboard', first_goal_ns=1_000_000_000, end_ns=4_000_000_000)
    planned = build_swarm_report(record)['swarm']['planned_min_separation']
    assert planned['pair'] == ['cf1', 'cf2'] and planned['conflict']
    # The check samples every breakpoint and refines where the bound allows a lower minimum:
    # it lands within its 0.01 refinement tolerance of the exact 0.5 at t = 2 s.
    assert planned['normalised_distance'] == pytest.approx(0.5, abs=0.01)
    assert planned['sim_time_s'] == pytest.approx(2.0, abs=0.05)
    assert planned['proven_lower_bound'] <= planned['normalised_distance']


def test_each_vehicles_delay_is_against_its_solo_plan():
    line = np.linspace(0.5, 2.5, 200)
    records = {'cf1': _record('cf1', np.stack([line, np.full(200, 0.5), np.ones(200)], 1), 3.0),
               'cf2': _record('cf2', np.stack([line, np.full(200, 1.5), np.ones(200)], 1), 4.5)}
    # cf1's first trajectory takes 20 s for its 2 m (it waited); cf2 never got one.
    slow = np.zeros((1, 3, 8))
    slow[0, :, 0], slow[0, 0, 1] = (0.5, 0.5, 1.0), 0.1
    records['cf1'].flown = [FlownSpan(PiecewisePolynomial(np.array([20.0]), slow), 1.0,
                                      np.inf, 1_000_000_000)]
    record = SwarmRecord(records, 'onboard', first_goal_ns=1_000_000_000, end_ns=4_000_000_000)
    delays = build_swarm_report(record)['swarm']['delay_against_solo']
    assert delays['cf2'] is None
    cf1 = delays['cf1']
    # Alone, 2 m at 1.5 m/s and 3 m/s^2 take under 3 s (a trapezoid: 2 m / 1.5 m/s + 0.5 s).
    assert 1.0 < cf1['solo_s'] < 3.0
    assert cf1['planned_s'] == 20.0 and cf1['delay_s'] == pytest.approx(20.0 - cf1['solo_s'])
