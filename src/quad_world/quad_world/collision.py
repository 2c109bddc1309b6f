"""Collision check of a trajectory against the inflated occupancy map (pure: no ROS).

A min-snap curve can leave the corridor of its waypoints' straight segments and cut through an
obstacle although every waypoint and segment is free. The check samples every segment and walks
the straight chord between every two consecutive samples through the grid exactly
(OccupancyMap.blocked_chords: every voxel a chord touches is looked up, an occupied voxel's edge
or corner included), so a curve that clips a voxel's corner between two samples is caught too.
What is left is the curve's departure from its chords: on a chord of duration dt it is at most
dt^2 / 8 * max|acceleration| (the error bound of linear interpolation), and the samples are
dense enough that this stays below CHORD_DEVIATION_VOXELS voxel edges, with max|acceleration|
bounded rigorously per segment (Bernstein coefficients), as is the speed that keeps samples at
most `spacing_fraction` voxel edges apart. The trajectory server repairs what this finds
(quad_trajectory.collision); the planner asks it whether the rest of the trajectory in force
still keeps clear of the map after a world update.
"""
from __future__ import annotations

import math

import numpy as np

from quad_model.polynomial import PiecewisePolynomial, derivative_factors

POSITION_AXES = 3
DEFAULT_SPACING_FRACTION = 0.25
"""[voxel edges] the default spacing of the samples along the path: the trajectory server's
collision_sample_fraction and the planner's check of the trajectories in force."""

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


def collision_times(trajectory: PiecewisePolynomial, occupancy_map, spacing_fraction: float,
                    escape_radius: float = 0.0, since: float = 0.0) -> np.ndarray:
    """[s] the sample times, and the midpoint times of the chords between samples, from `since`
    on (trajectory time) at which the trajectory touches an occupied voxel or leaves the bounds.

    escape_radius [m]: a trajectory that starts inside the inflated margin (the vehicle skimming
    an obstacle) may cross occupied voxels within this distance of its start while on its first
    segment, on its way out to free space; nothing else is exempt."""
    resolution = occupancy_map.resolution
    times = collision_sample_times(trajectory, spacing_fraction * resolution,
                                   CHORD_DEVIATION_VOXELS * resolution)
    positions = trajectory.evaluate(times)[:, :POSITION_AXES]
    occupied = occupancy_map.is_occupied(positions)
    blocked = occupancy_map.blocked_chords(positions)
    if escape_radius > 0.0:
        near = ((np.linalg.norm(positions - positions[0], axis=1) <= escape_radius)
                & (trajectory.segment_index(times) == 0))
        occupied &= ~near
        blocked &= ~(near[:-1] & near[1:])
    chord_times = 0.5 * (times[:-1] + times[1:])
    bad = np.sort(np.concatenate([times[occupied], chord_times[blocked]]))
    return bad[bad >= since]


def colliding_segments(trajectory: PiecewisePolynomial, occupancy_map,
                       spacing_fraction: float, escape_radius: float = 0.0) -> np.ndarray:
    """Sorted indices of the segments with a sample, or a chord between samples, touching an
    occupied voxel (or out of bounds); escape_radius as in collision_times."""
    bad = collision_times(trajectory, occupancy_map, spacing_fraction, escape_radius)
    return np.unique(trajectory.segment_index(bad))


def first_collision(trajectory: PiecewisePolynomial, occupancy_map, spacing_fraction: float,
                    since: float = 0.0):
    """[s] (trajectory time) the first time at or after `since` the trajectory touches an
    occupied voxel or leaves the bounds, or None when the rest of it keeps clear."""
    bad = collision_times(trajectory, occupancy_map, spacing_fraction, since=since)
    return float(bad[0]) if bad.size else None
