"""Every trajectory a recorded flight used, exported for a real Crazyflie (quad-cf export).

quad-fly writes report.json, whose `trajectories` lists those that were in force, each with its
switch time and its `polynomial` (a trajectory the controller dropped never flew); with
--record also the flight's bag (FLIGHT/bag/), with every /trajectory message
(quad_msgs/PolynomialTrajectory, stamped with its switch time). The bag's messages are read when
there is a bag (those in force, by switch time, when there is also a report); else the
report's polynomials (a report of an older quad-fly has none). Each one is written as
trajectory-NN.csv and trajectory-NN.poly4d (quad_crazyflie.export), NN in the order flown; one
that needs more than the memory's 31 pieces is listed with the reason instead. The summary
printed and written to DIR/export.json gives each file's switch time, pieces, bytes and float32
error.
"""
from __future__ import annotations

import json
import pathlib

from quad_common.names import TRAJECTORY
from quad_common.stamps import NANOSECONDS_PER_SECOND
from quad_common.trajectories import TrajectoryMessageError, trajectory_from_msg
from quad_crazyflie.export import CrazyflieExport, PieceLimitError

# [s] a report's switch_time_s is the stamp printed in seconds; matched within this
SWITCH_TIME_MATCH_S = 1e-6


class FlightExportError(ValueError):
    """A flight folder or bag that holds no trajectory to export."""


def bag_folder(flight):
    """The bag of a flight folder (FLIGHT/bag), FLIGHT itself when it is a bag, or None."""
    path = pathlib.Path(flight)
    for candidate in (path / 'bag', path):
        if (candidate / 'metadata.yaml').exists():
            return candidate
    return None


def reported_trajectories(flight) -> list:
    """[(switch time [ns], PiecewisePolynomial)] of report.json's trajectories in force."""
    from quad_trajectory.trajectory_io import TrajectoryFileError, trajectory_from_dict
    report = pathlib.Path(flight) / 'report.json'
    if not report.exists():
        raise FlightExportError(f'{flight}: no rosbag2 bag and no report.json here (a quad-fly '
                                'output folder, or its bag/)')
    found = []
    try:
        for span in json.loads(report.read_text()).get('trajectories') or []:
            if 'polynomial' not in span:
                raise FlightExportError(f'{report}: its trajectories have no polynomial (an '
                                        'older quad-fly: export its bag, quad-fly --record)')
            found.append((round(float(span['switch_time_s']) * NANOSECONDS_PER_SECOND),
                          trajectory_from_dict(span['polynomial'], str(report))))
    except (ValueError, TypeError, KeyError, AttributeError, TrajectoryFileError) as error:
        raise FlightExportError(f'{report}: no trajectories list: {error}') from None
    return found


def recorded_trajectories(bag) -> list:
    """[(switch time [ns], PiecewisePolynomial)] of every /trajectory message, in stamp order,
    each stamp once."""
    from quad_msgs.msg import PolynomialTrajectory
    from rclpy.serialization import deserialize_message
    from rosbags.rosbag2 import Reader, ReaderError
    found = {}
    try:
        with Reader(bag) as reader:
            connections = [c for c in reader.connections if c.topic == TRAJECTORY]
            for _, _, raw in reader.messages(connections=connections):
                msg = deserialize_message(bytes(raw), PolynomialTrajectory)
                stamp = msg.header.stamp.sec * NANOSECONDS_PER_SECOND + msg.header.stamp.nanosec
                found.setdefault(stamp, trajectory_from_msg(msg))
    except (ReaderError, TrajectoryMessageError) as error:
        raise FlightExportError(f'{bag}: {error}') from None
    return sorted(found.items())


def in_force_switch_times(flight) -> list | None:
    """[s] the switch times report.json lists as in force, or None without a report."""
    report = pathlib.Path(flight) / 'report.json'
    if not report.exists():
        return None
    try:
        spans = json.loads(report.read_text()).get('trajectories') or []
        return [float(span['switch_time_s']) for span in spans]
    except (ValueError, TypeError, KeyError, AttributeError) as error:
        raise FlightExportError(f'{report}: no trajectories list: {error}') from None


def _flown(recorded: list, switch_times) -> list:
    if switch_times is None:
        return recorded
    return [(stamp, trajectory) for stamp, trajectory in recorded
            if any(abs(stamp / NANOSECONDS_PER_SECOND - s) <= SWITCH_TIME_MATCH_S
                   for s in switch_times)]


def export_flight(flight, out) -> dict:
    """Write the exports of every trajectory `flight` used into `out`; the summary."""
    bag = bag_folder(flight)
    if bag is None:
        flown, source = reported_trajectories(flight), pathlib.Path(flight) / 'report.json'
    else:
        flown = _flown(recorded_trajectories(bag), in_force_switch_times(pathlib.Path(flight)))
        source = bag
    if not flown:
        raise FlightExportError(f'{source}: no trajectory to export')
    out = pathlib.Path(out)
    out.mkdir(parents=True, exist_ok=True)
    entries = []
    for number, (stamp, trajectory) in enumerate(flown, start=1):
        entry = {'switch_time_s': stamp / NANOSECONDS_PER_SECOND,
                 'segments': trajectory.num_segments}
        try:
            export = CrazyflieExport.of(trajectory)
        except PieceLimitError as error:
            entry['refused'] = str(error)
        else:
            name = f'trajectory-{number:02d}'
            export.write_csv(out / f'{name}.csv')
            export.write_poly4d(out / f'{name}.poly4d')
            entry.update(csv=f'{name}.csv', poly4d=f'{name}.poly4d',
                         crazyflie=export.report().as_dict())
        entries.append(entry)
    summary = {'source': str(source), 'trajectories': entries}
    (out / 'export.json').write_text(json.dumps(summary, indent=1) + '\n')
    return summary
