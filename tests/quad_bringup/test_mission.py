"""A mission is checked before anything starts: the world and the vehicle are set once for every
node, a --params file cannot contradict them, and the crazyflie preset brings its gains."""
import pytest
import yaml

from quad_bringup.mission.mission import (MissionError, build_mission, mission_parameters,
                                          parameter_files, write_parameters)
from quad_common import names
from quad_config.paths import config_file

NODES = (names.PLANNER_NODE, names.TRAJECTORY_NODE, names.CONTROLLER_NODE, names.SIM_NODE)


def test_the_vehicle_and_the_world_are_set_once_for_every_node(tmp_path):
    mission = build_mission('maze', vehicle='crazyflie', out_dir=tmp_path)
    assert mission.vehicle.name == 'crazyflie' and mission.world.source.endswith('maze.json')
    parameters = {node: section['ros__parameters']
                  for node, section in mission_parameters(mission).items()}
    assert {node for node in NODES if parameters[node].get('vehicle') == 'crazyflie'} == {
        names.TRAJECTORY_NODE, names.CONTROLLER_NODE, names.SIM_NODE}
    assert parameters[names.PLANNER_NODE]['world_file'] == parameters[names.SIM_NODE][
        'world_file'] == str(mission.world_file)
    assert all(parameters[node]['use_sim_time'] for node in NODES)


def test_a_preset_brings_its_controller_gains_and_a_vehicle_file_does_not(tmp_path):
    generated = tmp_path / 'params.yaml'
    crazyflie = build_mission(vehicle='crazyflie', out_dir=tmp_path / 'a')
    assert parameter_files(crazyflie, names.CONTROLLER_NODE, generated) == [
        config_file('controller.yaml'), config_file('controller_crazyflie.yaml'), generated]
    assert config_file('controller_crazyflie.yaml') not in parameter_files(
        crazyflie, names.SIM_NODE, generated)
    noisy = build_mission(vehicle='crazyflie', odom_noise='mocap', out_dir=tmp_path / 'c')
    assert parameter_files(noisy, names.CONTROLLER_NODE, generated) == [
        config_file('controller.yaml'), config_file('controller_crazyflie.yaml'),
        config_file('controller_odom_noise_mocap.yaml'), generated]
    vehicle_file = tmp_path / 'mine.yaml'
    vehicle_file.write_text(config_file('vehicles/crazyflie.yaml').read_text())
    custom = build_mission(vehicle=str(vehicle_file), out_dir=tmp_path / 'b')
    assert parameter_files(custom, names.CONTROLLER_NODE, generated) == [
        config_file('controller.yaml'), generated]
    assert mission_parameters(custom)[names.SIM_NODE]['ros__parameters']['vehicle'] == str(
        vehicle_file.resolve())


@pytest.mark.parametrize('section, words', [
    ({'quad_control': {'ros__parameters': {'vehicle': 'crazyflie'}}}, 'set it with --vehicle'),
    ({'quad_sim': {'ros__parameters': {'world_file': 'maze'}}}, 'set it with --world'),
    ({'/**': {'ros__parameters': {'use_sim_time': False}}}, 'quad-fly sets it'),
    ({'quad_pilot': {'ros__parameters': {}}}, 'no node named quad_pilot'),
])
def test_a_params_file_cannot_contradict_what_quad_fly_sets_once(tmp_path, section, words):
    path = tmp_path / 'params.yaml'
    path.write_text(yaml.safe_dump(section))
    with pytest.raises(MissionError, match=words):
        build_mission(params_file=path, out_dir=tmp_path / 'out')


@pytest.mark.parametrize('arguments, words', [
    (dict(vehicle='falcon'), "'falcon' is not a file and not a shipped vehicle"),
    (dict(world_file='atlantis'), "'atlantis' is not a file and not a shipped world"),
])
def test_unknown_presets_and_worlds_are_refused(tmp_path, arguments, words):
    with pytest.raises(MissionError, match=words):
        build_mission(out_dir=tmp_path, **arguments)


def test_the_generated_parameters_repeat_the_mission_node_by_node(tmp_path):
    mission = build_mission(vehicle='crazyflie', out_dir=tmp_path)
    written = yaml.safe_load(write_parameters(mission).read_text())
    assert written == mission_parameters(mission)
