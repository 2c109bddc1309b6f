"""The shipped Foxglove layout (config/foxglove/quadflight.json, the format of the app's "Import
from file"): where it is and which topics and message fields its panels use (no rclpy)."""
from __future__ import annotations

import pathlib

from quad_common import names
from quad_config.files import read_json
from quad_config.paths import config_file

LAYOUT_FILE = 'foxglove/quadflight.json'


def layout_path() -> pathlib.Path:
    return config_file(LAYOUT_FILE)


def load_layout(path=None) -> dict:
    return read_json(path or layout_path(), ValueError, 'Foxglove layout')


def panel_ids(tree) -> list:
    """The panel ids of a layout's split tree, in order."""
    if isinstance(tree, str):
        return [tree]
    return panel_ids(tree['first']) + panel_ids(tree['second'])


def _split_path(value: str) -> tuple:
    """('/topic', 'field.path') of a message path such as '/odom.pose.pose.position.x'."""
    topic, _, field = value.partition('.')
    return topic, field


def plotted_fields(layout: dict) -> list:
    """(panel id, topic, field path) of every plotted series."""
    return [(panel, *_split_path(series['value']))
            for panel, config in layout['configById'].items() if panel.startswith('Plot!')
            for series in config['paths']]


def layout_topics(layout: dict) -> set:
    """Every topic a panel of the layout shows or publishes (a 3-D panel always reads the
    transforms, /tf and /tf_static)."""
    topics = {topic for _, topic, _ in plotted_fields(layout)}
    for panel, config in layout['configById'].items():
        if panel.startswith('3D!'):
            topics |= {names.TF, names.TF_STATIC}
            topics |= {t for t, settings in config['topics'].items() if settings.get('visible')}
            if 'publish' in config:
                topics.add(config['publish']['poseTopic'])
        elif panel.startswith('RawMessages!'):
            topics.add(_split_path(config['topicPath'])[0])
    return topics


SWARM_LAYOUT_FILE = 'foxglove_layout.json'
# One colour per vehicle (Sasha Trubetskoy's distinct colours, as the shipped layout's), cycled.
VEHICLE_COLORS = ('#e6194b', '#3cb44b', '#4363d8', '#f58231', '#911eb4', '#42d4f4', '#f032e6',
                  '#bfef45', '#469990', '#9a6324', '#800000', '#000075')


def _line(color: str, width: float) -> dict:
    return {'visible': True, 'lineWidth': width, 'gradient': [f'{color}ff', f'{color}ff']}


def swarm_layout(vehicles, base: dict = None) -> dict:
    """The shipped layout made for a swarm's `vehicles` (names), showing what a swarm's graph
    publishes: its 3-D panel every vehicle's frame (map -> cfN on /tf), planned path, trajectory
    and goal in the vehicle's colour, from the map frame, its pose tool sending the first
    vehicle's goals; a plot of each vehicle's position (/cfN/odom); the first vehicle's control
    status. The one-vehicle panels of streams a swarm has not (the rotor speeds, the tracking
    error) are left out."""
    import copy
    layout = copy.deepcopy(base or load_layout())
    configs = layout['configById']
    scene = configs['3D!quadflight']
    scene['followTf'], scene['followMode'] = names.MAP_FRAME, 'follow-none'
    topics = {names.WORLD_MARKERS: {'visible': True}}
    transforms = {f'frame:{names.MAP_FRAME}': {'visible': True}}
    for index, vehicle in enumerate(vehicles):
        color = VEHICLE_COLORS[index % len(VEHICLE_COLORS)]

        def topic(name, vehicle=vehicle):
            return names.vehicle_topic(vehicle, name)
        topics[topic(names.PLANNED_PATH)] = _line(color, 0.015)
        topics[topic(names.TRAJECTORY_PATH)] = _line(color, 0.02)
        topics[topic(names.GOAL_POSE)] = {'visible': True}
        transforms[f'frame:{names.vehicle_frame(vehicle)}'] = {'visible': True}
    scene['topics'], scene['transforms'] = topics, transforms
    scene['publish']['poseTopic'] = names.vehicle_topic(vehicles[0], names.GOAL_POSE)
    position = configs['Plot!position']
    position['title'] = 'Position of each vehicle [m]'
    position['paths'] = [
        {'value': f'{names.vehicle_topic(vehicle, names.ODOM)}.pose.pose.position.{axis}',
         'enabled': True, 'timestampMethod': 'headerStamp', 'label': f'{vehicle} {axis}',
         'color': VEHICLE_COLORS[index % len(VEHICLE_COLORS)]}
        for index, vehicle in enumerate(vehicles) for axis in 'xyz']
    status = next(panel for panel in configs if panel.startswith('RawMessages!'))
    configs[status]['topicPath'] = names.vehicle_topic(vehicles[0], configs[status]['topicPath'])
    layout['configById'] = {panel: configs[panel]
                            for panel in ('3D!quadflight', 'Plot!position', status)}
    layout['layout'] = {'direction': 'row', 'splitPercentage': 62,
                        'first': {'direction': 'column', 'splitPercentage': 80,
                                  'first': '3D!quadflight', 'second': status},
                        'second': 'Plot!position'}
    return layout


def write_swarm_layout(vehicles, out_dir) -> pathlib.Path:
    """The swarm's layout into out_dir (Foxglove: Layouts, Import from file)."""
    import json
    path = pathlib.Path(out_dir) / SWARM_LAYOUT_FILE
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(swarm_layout(vehicles), indent=1) + '\n')
    return path
