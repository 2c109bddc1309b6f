"""Collision check of a trajectory against the inflated occupancy map, and the repair step
(pure core; the map is quad_world's OccupancyMap, the planner's shared on /occupancy_map).

A min-snap curve can leave the corridor of its waypoints' straight segments and cut through an
obstacle although every waypoint and segment is free. The check samples every segment and walks
the straight chord between every two consecutive samples through the grid exactly
(OccupancyMap.blocked_chords: every voxel a chord touches is looked up, an occupied voxel's edge
or corner included), so a curve that clips a voxel's corner between two samples is caught too.
What is left is the curve's departure from its chords: on a chord of duration dt it is at most
dt^2 / 8 * max|acceleration| (the error bound of linear interpolation), and the samples are
dense enough that this stays below CHORD_DEVIATION_VOXELS voxel edges, with max|acceleration|
bounded rigorously per segment (Bernstein coefficients), as is the speed that keeps samples at
most `spacing_fraction` voxel edges apart.

Repair (Richter, Bry & Roy 2013): insert the midpoint of the straight segment between the two
waypoints of each offending trajectory segment and re-solve; the curve is pulled ever closer to
the straight segments. That works because they keep a positive clearance: quad_planner's grid
path never cuts a corner and its line-of-sight pruning refuses a segment through an occupied
voxel's edge or corner, so no segment touches an occupied voxel (with the old corner-cutting
path some did, at zero clearance, and no number of rounds sufficed). Measured on 6000 random
missions in the shipped worlds (1500 free start/goal pairs each): at most 6 rounds, 89 % need
none or one. Replacing a segment's points by its grid path after two failed rounds (the
textbook fallback) was tried and made the tail longer: the many new waypoints move the curve
of the neighbouring segments, which then collide in turn.
"""
from __future__ import annotations

import math

import numpy as np

from quad_model.polynomial import PiecewisePolynomial, derivative_factors
from quad_trajectory.errors import TrajectoryError, TrajectoryErrorCode
from quad_trajectory.waypoints import POSITION_AXES

CHORD_DEVIATION_VOXELS = 1e-4
"""[voxel edges] the most the curve strays from the chords the check walks: a voxel the curve
enters less deeply than this (10 micrometres at 0.1 m voxels, the inflation margin being 0.2 m)
could go unseen."""


def derivative_bounds(trajectory: PiecewisePolynomial, derivative: int) -> np.ndarray:
    """(num_segments,) upper bounds of the norm of the position's `derivative`-th time
    derivative over each segment [m/s^derivative]. Per axis, a polynomial on [0, 1] lies within
    the range of its Bernstein coefficients; the axes' bounds combine in quadrature."""
    degree = trajectory.order - derivative
    if degree < 0:
        return np.zeros(trajectory.num_segments)
    factors = derivative_factors(trajectory.order, derivative)[derivative:]
    # Coefficients of the derivative in s = tau / T, lowest order first.
    power = trajectory.coefficients[:, :POSITION_AXES, derivative:] * factors * (
        trajectory.segment_durations[:, None, None] ** np.arange(degree + 1))
    to_bernstein = np.array([[math.comb(j, k) / math.comb(degree, k) if k <= j else 0.0
                              for k in range(degree + 1)] for j in range(degree + 1)])
    bernstein = power @ to_bernstein.T
    return np.sqrt((np.abs(bernstein).max(axis=2) ** 2).sum(axis=1))


def collision_sample_times(trajectory: PiecewisePolynomial, spacing: float,
                           chord_deviation: float = math.inf) -> np.ndarray:
    """[s] sample times, per segment dense enough that samples are <= `spacing` [m] apart and
    the curve departs from the chords between them by <= `chord_deviation` [m]."""
    durations = trajectory.segment_durations
    by_spacing = derivative_bounds(trajectory, 1) * durations / spacing
    by_deviation = durations * np.sqrt(derivative_bounds(trajectory, 2) / (8.0 * chord_deviation))
    counts = np.maximum(np.ceil(np.maximum(by_spacing, by_deviation)).astype(int), 1) + 1
    pieces = [start + np.linspace(0.0, duration, count) for start, duration, count
              in zip(trajectory.breakpoints[:-1], durations, counts)]
    return np.concatenate(pieces)


def colliding_segments(trajectory: PiecewisePolynomial, occupancy_map,
                       spacing_fraction: float) -> np.ndarray:
    """Sorted indices of the segments with a sample, or a chord between samples, touching an
    occupied voxel (or out of bounds)."""
    resolution = occupancy_map.resolution
    times = collision_sample_times(trajectory, spacing_fraction * resolution,
                                   CHORD_DEVIATION_VOXELS * resolution)
    positions = trajectory.evaluate(times)[:, :POSITION_AXES]
    occupied = occupancy_map.is_occupied(positions)
    blocked = occupancy_map.blocked_chords(positions)
    chord_times = 0.5 * (times[:-1] + times[1:])
    bad = np.concatenate([times[occupied], chord_times[blocked]])
    return np.unique(trajectory.segment_index(bad))


def check_waypoint_path(waypoints: np.ndarray, occupancy_map) -> None:
    """TrajectoryError(COLLISION) unless every waypoint and every straight segment between
    consecutive ones is free: the repair relies on the segments' midpoints being free."""
    positions = waypoints[:, :POSITION_AXES]
    occupied = np.flatnonzero(occupancy_map.is_occupied(positions))
    if occupied.size:
        i = int(occupied[0])
        raise TrajectoryError(TrajectoryErrorCode.COLLISION,
                              f'waypoint {i} {_format(positions[i])} is occupied or outside '
                              'the bounds in the inflated map')
    blocked = np.flatnonzero(occupancy_map.blocked_chords(positions))
    if blocked.size:
        i = int(blocked[0])
        raise TrajectoryError(TrajectoryErrorCode.COLLISION,
                              f'the straight segment from waypoint {i} {_format(positions[i])}'
                              f' to {i + 1} {_format(positions[i + 1])} touches the inflated '
                              'map: not a collision-free path')


def insert_midpoints(waypoints: np.ndarray, segment_durations: np.ndarray, segments
                     ) -> tuple[np.ndarray, np.ndarray]:
    """Waypoints with the midpoint of each listed segment inserted, and the times with those
    segments' times halved (the total is unchanged)."""
    segments = set(int(i) for i in segments)
    points, times = [waypoints[0]], []
    for i in range(segment_durations.size):
        if i in segments:
            points.append(0.5 * (waypoints[i] + waypoints[i + 1]))
            times.extend([0.5 * segment_durations[i]] * 2)
        else:
            times.append(segment_durations[i])
        points.append(waypoints[i + 1])
    return np.array(points), np.array(times)


def _format(point) -> str:
    return '(' + ', '.join(f'{v:.3f}' for v in point) + ')'


def rounds_needed_message(rounds: int, segments) -> str:
    segments = ', '.join(str(int(i)) for i in segments)
    plural = '' if rounds == 1 else 's'
    return (f'the trajectory still collides with the inflated map in segment(s) {segments} '
            f'after {rounds} repair round{plural}')
