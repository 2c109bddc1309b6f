"""Trajectory files (pure core): the project's JSON and the JSON summary of a build that quad-traj
prints. The Crazyflie's files (the uav_trajectories CSV, the raw poly4d upload) are
quad_crazyflie.export's.

JSON (quad-traj --output): {"format": "quadflight-polynomial-trajectory", "version": 1,
"frame_id": "map", "order": 7, "segment_durations": [T_0, ...],
"coefficients": {"x": [[c_0, ..., c_7] per segment], "y": ..., "z": ..., "yaw": ...}} with
coefficient k of segment i multiplying tau^k (tau in seconds from the segment start), SI units:
the layout of quad_msgs/PolynomialTrajectory, unflattened.
"""
from __future__ import annotations

import json
import pathlib

import numpy as np

from quad_common.names import MAP_FRAME
from quad_config.files import read_json as read_json_file
from quad_model.polynomial import AXES_XYZ_YAW, PiecewisePolynomial

JSON_FORMAT = 'quadflight-polynomial-trajectory'
JSON_VERSION = 1


class TrajectoryFileError(ValueError):
    """A trajectory file that cannot be read or does not describe a trajectory."""


def _four_axes(trajectory: PiecewisePolynomial) -> np.ndarray:
    """(n, 4, order + 1) coefficients of x, y, z, yaw (a missing yaw is zero)."""
    coefficients = np.zeros((trajectory.num_segments, len(AXES_XYZ_YAW), trajectory.order + 1))
    axes = min(trajectory.num_axes, len(AXES_XYZ_YAW))
    coefficients[:, :axes] = trajectory.coefficients[:, :axes]
    return coefficients


def trajectory_to_dict(trajectory: PiecewisePolynomial, frame_id: str = MAP_FRAME) -> dict:
    coefficients = _four_axes(trajectory)
    return {
        'format': JSON_FORMAT, 'version': JSON_VERSION, 'frame_id': frame_id,
        'order': trajectory.order, 'segment_durations': trajectory.segment_durations.tolist(),
        'coefficients': {axis: coefficients[:, a].tolist()
                         for a, axis in enumerate(AXES_XYZ_YAW)},
    }


def trajectory_from_dict(data, source: str = '<trajectory>') -> PiecewisePolynomial:
    """The trajectory of a parsed JSON document, or TrajectoryFileError naming the problem."""
    if not isinstance(data, dict) or data.get('format') != JSON_FORMAT:
        raise TrajectoryFileError(f'{source}: not a {JSON_FORMAT} document')
    try:
        durations = np.asarray(data['segment_durations'], dtype=np.float64)
        axes = [np.asarray(data['coefficients'][axis], dtype=np.float64)
                for axis in AXES_XYZ_YAW]
        return PiecewisePolynomial(durations, np.stack(axes, axis=1))
    except (KeyError, TypeError, ValueError) as error:
        raise TrajectoryFileError(f'{source}: malformed trajectory: {error}') from None


def write_json(path, trajectory: PiecewisePolynomial, frame_id: str = MAP_FRAME) -> None:
    pathlib.Path(path).write_text(json.dumps(trajectory_to_dict(trajectory, frame_id), indent=1)
                                  + '\n')


def read_json(path) -> PiecewisePolynomial:
    data = read_json_file(path, TrajectoryFileError, 'trajectory')
    return trajectory_from_dict(data, str(path))


def _costs_dict(costs: np.ndarray) -> dict:
    named = {axis: float(value) for axis, value in zip(AXES_XYZ_YAW, costs)}
    named['mean'] = float(np.mean(costs[:3]))
    return named


def result_summary(result) -> dict:
    """The JSON-ready summary of a builder.TrajectoryResult (what quad-traj prints)."""
    return {
        'segment_durations': result.segment_durations.tolist(),
        'total_time': result.total_time_s,
        'cost': _costs_dict(result.costs),
        'iterations': result.iterations,
        'solve_time_s': result.solve_time_s,
        'num_waypoints': result.num_waypoints,
        'waypoints': result.waypoints.tolist(),
        'merged_waypoints': result.merged_waypoints,
        'initial_segment_durations': result.initial_segment_durations.tolist(),
        'initial_cost': _costs_dict(result.initial_costs),
        'optimization_stop': result.optimization_stop,
        'repair_rounds': result.repair_rounds,
        'time_scale': result.time_scale,
        'binding_limit': result.binding_limit,
        'max_speed_mps': result.max_speed_mps,
        'max_acceleration_mps2': result.max_acceleration_mps2,
        'stage_times_s': {
            'min_snap': result.min_snap_time_s,
            'time_optimization': result.time_optimization_time_s,
            'repair': result.repair_time_s,
            'feasibility': result.feasibility_time_s,
        },
    }
