"""Trajectory JSON files and the build summary (the CSV: tests/quad_crazyflie/test_export.py)."""
import json

import numpy as np
import pytest

from quad_model.polynomial import PiecewisePolynomial
from quad_trajectory.builder import build_trajectory
from quad_trajectory.config import TrajectoryConfig
from quad_trajectory.trajectory_io import (TrajectoryFileError, read_json, result_summary,
                                           trajectory_from_dict, write_json)


def trajectory(num_axes=3, order=7):
    rng = np.random.default_rng(4)
    return PiecewisePolynomial([0.5, 1.25, 2.0], rng.normal(size=(3, num_axes, order + 1)))


def test_json_round_trip_adds_a_zero_yaw(tmp_path):
    original = trajectory()
    write_json(tmp_path / 't.json', original)
    data = json.loads((tmp_path / 't.json').read_text())
    assert data['order'] == 7 and data['frame_id'] == 'map'
    assert np.array(data['coefficients']['x']).shape == (3, 8)
    back = read_json(tmp_path / 't.json')
    np.testing.assert_array_equal(back.segment_durations, original.segment_durations)
    np.testing.assert_array_equal(back.coefficients[:, :3], original.coefficients)
    np.testing.assert_array_equal(back.coefficients[:, 3], 0.0)


def test_bad_files_are_reported(tmp_path):
    with pytest.raises(TrajectoryFileError, match='cannot read'):
        read_json(tmp_path / 'missing.json')
    (tmp_path / 'bad.json').write_text('{')
    with pytest.raises(TrajectoryFileError, match='not valid JSON'):
        read_json(tmp_path / 'bad.json')
    with pytest.raises(TrajectoryFileError, match='not a'):
        trajectory_from_dict({'order': 7})
    with pytest.raises(TrajectoryFileError, match='malformed'):
        trajectory_from_dict({'format': 'quadflight-polynomial-trajectory',
                              'segment_durations': [1.0], 'coefficients': {'x': [[0.0] * 8]}})


def test_summary_is_json_and_carries_the_figures():
    waypoints = [[0.0, 0.0, 1.0], [1.0, 0.0, 1.0], [1.0, 1.0, 1.5]]
    result = build_trajectory(waypoints, TrajectoryConfig(time_budget_s=1e9))
    summary = json.loads(json.dumps(result_summary(result)))
    assert summary['segment_durations'] == result.segment_durations.tolist()
    assert summary['cost']['mean'] == pytest.approx(result.cost_mean)
    assert set(summary['cost']) == {'x', 'y', 'z', 'mean'}
    assert summary['total_time'] == pytest.approx(result.total_time_s)
    assert summary['iterations'] == result.iterations
    assert summary['solve_time_s'] == result.solve_time_s
