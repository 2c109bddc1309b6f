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
