"""The separation of vehicles in space-time, on the exact polynomials (pure: no ROS).

Two vehicles conflict when one's centre enters the other's downwash ellipsoid
(quad_model.separation.SeparationModel): their normalised distance d(t) = |diag(1/r)(p_i - p_j)|
drops below 1. The check samples d(t) over a time window on a grid that contains every segment
boundary and switch of both motions, and bounds what the samples can miss the way the obstacle
check bounds its chords (quad_world.collision): d is Lipschitz, |d'(t)| <= (s_i + s_j) / r_min
with s the Bernstein bound of each vehicle's speed on the segment in force and r_min the smallest
radius, so on an interval [a, b] of length h

    min d  >=  (d(a) + d(b) - L h) / 2,    L = (s_i + s_j) / r_min

(the point where the two cones from the ends meet). Intervals whose bound leaves a conflict
possible between two separated samples, or a minimum more than `tolerance` below the smallest
sample, are subdivided until neither holds (or the rounds run out: then the pair is reported as
not proven separated, never as separated). The result carries the closest sample (an upper
bound of the true minimum), the proven lower bound, and the first sampled conflict.
"""
from __future__ import annotations

import dataclasses
import itertools
import typing

import numpy as np

from quad_config.fields import documented, require_positive
from quad_model.separation import SeparationModel


@dataclasses.dataclass(frozen=True)
class SeparationCheck:
    """How finely the check samples, and how close to the true minimum it must come."""

    initial_step_s: float = documented(
        0.05, '[s] the first grid spacing (refined only where the bound needs it)')
    tolerance: float = documented(
        0.01, '[1] the proven lower bound is within this of the closest sample')
    subdivisions: int = documented(8, 'pieces an unresolved interval is cut into per round')
    max_rounds: int = documented(
        8, 'refinement rounds (8^8 finer than initial_step_s: far below float resolution of '
        'the polynomials in practice)')

    max_open_intervals: int = documented(
        200_000, 'intervals a round may refine at most: more (a motion that jumps, which no speed '
        'bound covers) and the pairs left open are reported unresolved, as conflicts, so that '
        'the memory of a check stays bounded (about 100 MB)')

    def __post_init__(self):
        require_positive(self, 'initial_step_s', 'tolerance', 'subdivisions', 'max_rounds',
                         'max_open_intervals')


@dataclasses.dataclass(frozen=True)
class Approach:
    """Two vehicles (indices i < j of the motions checked) at one time [s], at normalised
    distance `distance` [1] (< 1: a conflict)."""

    pair: tuple
    time: float
    distance: float


@dataclasses.dataclass(frozen=True)
class SeparationReport:
    """closest         the closest sampled approach (its distance bounds the minimum above)
    lower_bound        [1] proven: no pair comes closer than this over the window
    first_conflict     the earliest sampled conflict, or None
    conflicting_pairs  pairs (i < j) with a sampled conflict or not proven separated
    since, until       [s] the window checked"""

    closest: typing.Optional[Approach]
    lower_bound: float
    first_conflict: typing.Optional[Approach]
    conflicting_pairs: tuple
    since: float
    until: float

    @property
    def separated(self) -> bool:
        """Proven: every pair keeps normalised distance >= 1 over the whole window."""
        return self.lower_bound >= 1.0

    @property
    def minimum(self) -> float:
        """[1] the closest sampled normalised distance (inf with fewer than two motions)."""
        return np.inf if self.closest is None else self.closest.distance


def default_window(motions) -> tuple:
    """[s] (since, until): from the first start to the last end; before it every vehicle waits
    at its start and after it hovers at its end, so nothing outside changes the minimum."""
    return (min(m.start_time for m in motions), max(m.end_time for m in motions))


def check_separation(motions, model: SeparationModel = SeparationModel(), pairs=None,
                     since=None, until=None,
                     check: SeparationCheck = SeparationCheck()) -> SeparationReport:
    """The separation of every pair of `motions` (or of the `pairs` (i, j) given) over the
    window [since, until] [s] (default_window when None)."""
    motions = list(motions)
    pairs = (list(itertools.combinations(range(len(motions)), 2)) if pairs is None
             else [tuple(sorted(p)) for p in pairs])
    if since is None or until is None:
        window = default_window(motions) if motions else (0.0, 0.0)
        since = window[0] if since is None else since
        until = window[1] if until is None else until
    until = max(until, since)
    if not pairs:
        return SeparationReport(None, np.inf, None, (), since, until)
    return _Check(motions, model, np.array(pairs), since, until, check).run()


class _Check:
    def __init__(self, motions, model, pairs, since, until, check):
        self.motions, self.pairs, self.check = motions, pairs, check
        self.radii = model.radii
        self.lipschitz = 1.0 / float(self.radii.min())
        self.since, self.until = since, until

    def distances(self, index: np.ndarray, times: np.ndarray) -> np.ndarray:
        """Normalised distance of pairs `index` (n,) at `times` (n, k)."""
        result = np.empty(times.shape)
        first = np.empty(times.shape + (3,))
        second = np.empty(times.shape + (3,))
        for which, side in ((0, first), (1, second)):
            owners = self.pairs[index, which]
            for motion in np.unique(owners):
                rows = owners == motion
                side[rows] = self.motions[motion].positions(
                    times[rows].ravel()).reshape(times[rows].shape + (3,))
        result[...] = np.linalg.norm((first - second) / self.radii, axis=-1)
        return result

    def grid(self) -> np.ndarray:
        count = max(int(np.ceil((self.until - self.since) / self.check.initial_step_s)), 1)
        points = [np.linspace(self.since, self.until, count + 1)]
        involved = np.unique(self.pairs)
        points += [self.motions[m].breakpoints(self.since, self.until) for m in involved]
        return np.unique(np.concatenate(points))

    def slopes(self, index, begins, ends) -> np.ndarray:
        """L per interval: the bound of |d'| on it."""
        speeds = np.zeros(begins.shape)
        for which in (0, 1):
            owners = self.pairs[index, which]
            for motion in np.unique(owners):
                rows = owners == motion
                speeds[rows] += self.motions[motion].speed_bounds(
                    begins[rows].ravel(), ends[rows].ravel()).reshape(begins[rows].shape)
        return speeds * self.lipschitz

    def run(self) -> SeparationReport:
        times = self.grid()
        count = len(self.pairs)
        all_times = np.broadcast_to(times, (count, times.size))
        distance = self.distances(np.arange(count), all_times)
        self.samples = [(np.arange(count)[:, None].repeat(times.size, 1).ravel(),
                         all_times.ravel(), distance.ravel())]
        if times.size == 1:
            return self.report(np.full(1, distance.min()), [])
        # Intervals as flat arrays: pair, begin, end, distance at both ends, slope bound.
        index = np.arange(count)[:, None].repeat(times.size - 1, 1)
        begins, ends = all_times[:, :-1], all_times[:, 1:]
        slope = self.slopes(index, begins, ends)
        intervals = [a.ravel() for a in (index, begins, ends, distance[:, :-1],
                                         distance[:, 1:], slope)]
        lowers = []
        for _ in range(self.check.max_rounds):
            smallest = min(s[2].min() for s in self.samples)
            bound = 0.5 * (intervals[3] + intervals[4] - intervals[5]
                           * (intervals[2] - intervals[1]))
            open_ = ((bound < smallest - self.check.tolerance)
                     | ((bound < 1.0) & (intervals[3] >= 1.0) & (intervals[4] >= 1.0)))
            lowers.append(bound[~open_])
            if not open_.any():
                return self.report(np.concatenate(lowers), [])
            intervals = [a[open_] for a in intervals]
            if intervals[0].size > self.check.max_open_intervals:
                break
            intervals = self.subdivide(intervals)
        bound = 0.5 * (intervals[3] + intervals[4] - intervals[5] * (intervals[2] - intervals[1]))
        unresolved = np.unique(intervals[0][bound < 1.0])
        return self.report(np.concatenate(lowers + [bound]), unresolved)

    def subdivide(self, intervals):
        index, begins, ends, _, _, slope = intervals
        fractions = np.linspace(0.0, 1.0, self.check.subdivisions + 1)
        times = begins[:, None] + (ends - begins)[:, None] * fractions
        distance = self.distances(index, times)
        self.samples.append((index[:, None].repeat(times.shape[1], 1).ravel(), times.ravel(),
                             distance.ravel()))
        pieces = self.check.subdivisions
        return [index[:, None].repeat(pieces, 1).ravel(), times[:, :-1].ravel(),
                times[:, 1:].ravel(), distance[:, :-1].ravel(), distance[:, 1:].ravel(),
                slope[:, None].repeat(pieces, 1).ravel()]

    def report(self, lowers: np.ndarray, unresolved) -> SeparationReport:
        index = np.concatenate([s[0] for s in self.samples])
        times = np.concatenate([s[1] for s in self.samples])
        distance = np.concatenate([s[2] for s in self.samples])
        best = int(np.argmin(distance))
        closest = self.approach(index[best], times[best], distance[best])
        conflict = distance < 1.0
        first = None
        if conflict.any():
            earliest = np.flatnonzero(conflict)[np.argmin(times[conflict])]
            first = self.approach(index[earliest], times[earliest], distance[earliest])
        bad = set(np.unique(index[conflict]).tolist()) | set(np.asarray(unresolved).tolist())
        pairs = tuple(sorted(tuple(int(v) for v in self.pairs[p]) for p in bad))
        lower = min(float(lowers.min()) if lowers.size else np.inf, closest.distance)
        return SeparationReport(closest, lower, first, pairs, self.since, self.until)

    def approach(self, index, time, distance) -> Approach:
        i, j = self.pairs[int(index)]
        return Approach((int(i), int(j)), float(time), float(distance))
