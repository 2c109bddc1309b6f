"""quad-cf: the dry run, its one-line errors, and the export of a recorded flight's
trajectories (a bag written here as quad-fly --record writes one: MCAP, /trajectory messages
stamped with their switch times, and report.json's trajectories in force)."""
import json

import numpy as np
import pytest
from builtin_interfaces.msg import Time
from rclpy.serialization import serialize_message
from rosbags.rosbag2 import StoragePlugin, Writer

from quad_bringup import bagtypes
from quad_common.trajectories import trajectory_to_msg
from quad_crazyflie.export import read_poly4d, read_uav_csv, write_uav_csv
from quad_hardware.cf import main
from quad_model.polynomial import PiecewisePolynomial
from quad_trajectory.trajectory_io import trajectory_to_dict
from tests.quad_crazyflie.firmware import uav_trajectory

TYPE = 'quad_msgs/msg/PolynomialTrajectory'


def trajectory(segments: int, seed: int = 0) -> PiecewisePolynomial:
    rng = np.random.default_rng(seed)
    return PiecewisePolynomial(rng.uniform(0.5, 1.5, segments),
                               rng.normal(0.0, 0.1, (segments, 4, 8)))


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_the_dry_run_prints_the_sequence_and_its_replay(capsys, tmp_path):
    write_uav_csv(tmp_path / 't.csv', trajectory(3))
    code, out, err = run(capsys, 'fly', str(tmp_path / 't.csv'), '--uri',
                         'radio://0/80/2M/E7E7E7E7E7', '--dry-run', '--height', '0.7')
    assert (code, err) == (0, '')
    lines = out.splitlines()
    assert lines[0].endswith('memory_write(address=0, bytes=396)')
    assert any('takeoff(' in line and 'height=0.7' in line for line in lines)
    assert lines[-1].startswith("replayed on the firmware's commander") and \
        lines[-1].endswith('landed, motors off')


@pytest.mark.parametrize('argv, reason', [
    (['--uri', 'E7E7'], "is not a cflib URI"),
    (['--uri', 'radio://0/80/2M', '--timescale', '0'], 'timescale must be'),
    (['--uri', 'radio://0/80/2M', '--piece-offset', '30'], 'past the Crazyflie'),
])
def test_bad_input_is_one_line_and_exit_2(capsys, tmp_path, argv, reason):
    write_uav_csv(tmp_path / 't.csv', trajectory(3))
    code, out, err = run(capsys, 'fly', str(tmp_path / 't.csv'), '--dry-run', *argv)
    assert code == 2 and out == '' and err.count('\n') == 1 and reason in err


def test_a_file_that_is_not_an_export_is_refused(capsys, tmp_path):
    (tmp_path / 't.json').write_text('[]')
    code, _, err = run(capsys, 'fly', str(tmp_path / 't.json'), '--uri', 'usb://0',
                       '--dry-run')
    assert code == 2 and '.csv (uav_trajectories) or .poly4d' in err


def write_flight(folder, trajectories, in_force=None):
    """A flight folder: bag/ with /trajectory messages (each also written twice, as a latched
    topic is received by a late recorder), and report.json listing the ones in force."""
    with Writer(folder / 'bag', version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        connection = writer.add_connection('/trajectory', TYPE,
                                           msgdef=bagtypes.message_definition(TYPE),
                                           rihs01=bagtypes.type_hash(TYPE))
        for number, (stamp_s, polynomial) in enumerate(trajectories):
            stamp = Time(sec=int(stamp_s), nanosec=round((stamp_s % 1) * 1e9))
            data = serialize_message(trajectory_to_msg(polynomial, stamp))
            for copy in range(2):
                writer.write(connection, 1_000_000 * (2 * number + copy + 1), data)
    if in_force is not None:
        (folder / 'report.json').write_text(json.dumps(
            {'trajectories': [{'switch_time_s': s} for s in in_force]}))


def test_export_writes_every_trajectory_in_force(capsys, tmp_path):
    flown = [(0.5, trajectory(1, 1)), (2.25, trajectory(4, 2)), (3.0, trajectory(40, 3)),
             (4.5, trajectory(2, 4))]
    write_flight(tmp_path, flown, in_force=[0.5, 2.25, 3.0])   # the last one was dropped
    code, out, err = run(capsys, 'export', str(tmp_path), '--out', str(tmp_path / 'cf'))
    assert (code, err) == (0, '')
    summary = json.loads(out)
    assert summary == json.loads((tmp_path / 'cf' / 'export.json').read_text())
    entries = summary['trajectories']
    assert [e['switch_time_s'] for e in entries] == [0.5, 2.25, 3.0]
    assert [e.get('crazyflie', {}).get('pieces') for e in entries] == [2, 4, None]
    assert 'needs 40 pieces' in entries[2]['refused']
    module = uav_trajectory()
    for entry, (_, polynomial) in zip(entries[:2], flown):
        theirs = module.Trajectory()
        theirs.loadcsv(str(tmp_path / 'cf' / entry['csv']))
        assert theirs.duration == pytest.approx(polynomial.duration, rel=1e-12)
        np.testing.assert_allclose(theirs.eval(polynomial.duration / 3).pos,
                                   polynomial.evaluate(polynomial.duration / 3)[:3],
                                   rtol=0, atol=1e-12)
        pieces = read_poly4d(tmp_path / 'cf' / entry['poly4d'])
        np.testing.assert_allclose(pieces.as_trajectory().coefficients,
                                   read_uav_csv(tmp_path / 'cf' / entry['csv']).coefficients,
                                   rtol=2 ** -24, atol=0)


def test_export_without_a_report_takes_every_trajectory_and_a_bag_alone(capsys, tmp_path):
    write_flight(tmp_path, [(1.0, trajectory(3)), (2.0, trajectory(5))])
    code, out, _ = run(capsys, 'export', str(tmp_path / 'bag'), '--out', str(tmp_path / 'cf'))
    assert code == 0 and len(json.loads(out)['trajectories']) == 2


def test_export_of_a_folder_without_a_bag_or_report_is_one_line(capsys, tmp_path):
    code, _, err = run(capsys, 'export', str(tmp_path), '--out', str(tmp_path / 'cf'))
    assert code == 2 and 'no rosbag2 bag and no report.json' in err


def test_export_without_a_bag_reads_the_reports_polynomials(capsys, tmp_path):
    flown = trajectory(3, 5)
    (tmp_path / 'report.json').write_text(json.dumps({'trajectories': [
        {'switch_time_s': 1.5, 'polynomial': trajectory_to_dict(flown)}]}))
    code, out, err = run(capsys, 'export', str(tmp_path), '--out', str(tmp_path / 'cf'))
    assert (code, err) == (0, '')
    (entry,) = json.loads(out)['trajectories']
    assert entry['switch_time_s'] == 1.5 and entry['crazyflie']['pieces'] == 3
    np.testing.assert_array_equal(read_uav_csv(tmp_path / 'cf' / entry['csv']).coefficients,
                                  flown.coefficients)
    (tmp_path / 'report.json').write_text(json.dumps({'trajectories': [
        {'switch_time_s': 1.5}]}))
    code, _, err = run(capsys, 'export', str(tmp_path), '--out', str(tmp_path / 'cf'))
    assert code == 2 and 'have no polynomial' in err and '--record' in err


@pytest.mark.parametrize('options, expected', [
    ([], dict(relative=1, relative_yaw=0, reversed=0)),
    (['--relative-yaw', '--reversed', '--timescale', '2'],
     dict(relative=1, relative_yaw=1, reversed=1, timescale=2.0)),
    (['--absolute', '--id', '7'], dict(relative=0, trajectory_id=7)),
])
def test_the_raw_upload_flies_with_each_start_option(capsys, tmp_path, options, expected):
    from quad_crazyflie.export import CrazyflieExport
    from quad_hardware.cf import dry_run, flight_plan
    from quad_hardware.cf import _parser as parser
    CrazyflieExport.of(trajectory(4)).write_poly4d(tmp_path / 't.poly4d')
    plan = flight_plan(parser().parse_args(['fly', str(tmp_path / 't.poly4d'), '--uri',
                                            'radio://0/80/2M/E7E7E7E7E7', *options]))
    lines = dry_run(plan)
    (start,) = [line for line in lines if 'start_trajectory(' in line]
    for key, value in expected.items():
        assert f'{key}={value:.4g}' in start if isinstance(value, float) else \
            f'{key}={value}' in start
    assert ('go_to(' in '\n'.join(lines)) == ('--absolute' in options)
    assert lines[-1].endswith('landed, motors off')
