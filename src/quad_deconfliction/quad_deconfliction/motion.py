"""A vehicle's reference for all time, as the swarm's separation sees it (pure: no ROS).

A Motion is the trajectories in force one after another (the graph's TrajectorySchedule rule,
quad_model.schedule): piece k is in force from its start time [s] until the next piece's start;
before the first piece starts the vehicle hovers at the first piece's start point, and after the
last piece ends it hovers at that piece's end point. So a Motion answers where the vehicle is at
any time, which is what two vehicles' separation is measured on, including while one waits at its
start or hovers at its goal.

Speed bounds come from the polynomials themselves (quad_world.collision.derivative_bounds: the
Bernstein coefficients of each segment's velocity bound it over the whole segment), so the
separation check can bound what happens between its samples.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from quad_model.polynomial import PiecewisePolynomial
from quad_world.collision import derivative_bounds

POSITION_AXES = 3


def hover_trajectory(point, duration: float = 1.0) -> PiecewisePolynomial:
    """A 7th-order trajectory that stays at `point` (3,) [m] for `duration` [s]."""
    coefficients = np.zeros((1, POSITION_AXES, 8))
    coefficients[0, :, 0] = np.asarray(point, dtype=np.float64).reshape(POSITION_AXES)
    return PiecewisePolynomial(np.array([float(duration)]), coefficients)


@dataclasses.dataclass(frozen=True, eq=False)
class Motion:
    """Trajectories in force one after another: `pieces` ((start_time [s], trajectory), ...)
    with strictly increasing start times on the graph's clock."""

    pieces: tuple

    def __post_init__(self):
        pieces = tuple((float(start), trajectory) for start, trajectory in self.pieces)
        if not pieces:
            raise ValueError('a motion needs at least one trajectory')
        starts = np.array([start for start, _ in pieces])
        if not np.all(np.isfinite(starts)) or np.any(np.diff(starts) <= 0):
            raise ValueError(f'motion start times must be finite and increasing, got '
                             f'{starts.tolist()}')
        for _, trajectory in pieces:
            if trajectory.num_axes < POSITION_AXES:
                raise ValueError('a motion\'s trajectories need x, y and z axes')
        object.__setattr__(self, 'pieces', pieces)
        ends = [min(start + trajectory.duration, following)
                for (start, trajectory), following in zip(pieces, [*starts[1:], np.inf])]
        object.__setattr__(self, '_starts', starts)
        object.__setattr__(self, '_ends', np.array(ends))

    @classmethod
    def single(cls, trajectory: PiecewisePolynomial, start_time: float = 0.0) -> 'Motion':
        return cls(((start_time, trajectory),))

    @classmethod
    def hover(cls, point, start_time: float = 0.0) -> 'Motion':
        """Hovering at `point` [m] for all time."""
        return cls.single(hover_trajectory(point), start_time)

    @classmethod
    def from_schedule(cls, schedule) -> 'Motion':
        """The motion of a quad_model TrajectorySchedule (its entries in force order)."""
        return cls(tuple((entry.start_time, entry.trajectory) for entry in schedule))

    @property
    def start_time(self) -> float:
        """[s] when the first piece starts (before it, the vehicle waits at its start)."""
        return float(self._starts[0])

    @property
    def end_time(self) -> float:
        """[s] when the last piece ends (after it, the vehicle hovers at its end point)."""
        start, trajectory = self.pieces[-1]
        return start + trajectory.duration

    @property
    def start_point(self) -> np.ndarray:
        return self.pieces[0][1].evaluate(0.0)[:POSITION_AXES]

    @property
    def end_point(self) -> np.ndarray:
        start, trajectory = self.pieces[-1]
        return trajectory.evaluate(trajectory.duration)[:POSITION_AXES]

    def piece_index(self, times) -> np.ndarray:
        """Index of the piece in force at each time (the first one before the motion starts)."""
        return np.maximum(np.searchsorted(self._starts, times, side='right') - 1, 0)

    def positions(self, times) -> np.ndarray:
        """(k, 3) [m] the reference position at each of `times` (k,) [s]."""
        times = np.atleast_1d(np.asarray(times, dtype=np.float64))
        result = np.empty((times.size, POSITION_AXES))
        index = self.piece_index(times)
        for k, (start, trajectory) in enumerate(self.pieces):
            chosen = index == k
            if chosen.any():
                result[chosen] = trajectory.evaluate(times[chosen] - start)[:, :POSITION_AXES]
        return result

    def derivatives_at(self, time: float, max_derivative: int = 3) -> np.ndarray:
        """(max_derivative + 1, 3) position, velocity, ... at one time [s] (zero derivatives
        while waiting before the start or hovering after the end)."""
        k = int(self.piece_index(time))
        start, trajectory = self.pieces[k]
        local = float(time) - start
        values = trajectory.evaluate_derivatives(local, max_derivative)[:, :POSITION_AXES]
        if local < 0.0 or local > trajectory.duration:
            values[1:] = 0.0
        return values

    def switched(self, switch_time: float, trajectory: PiecewisePolynomial) -> 'Motion':
        """This motion until `switch_time` [s], then `trajectory` (started then), as a replan's
        schedule: the pieces that start at or after the switch are dropped."""
        kept = tuple(piece for piece in self.pieces if piece[0] < switch_time)
        return Motion(kept + ((switch_time, trajectory),))

    def time_scaled(self, scale: float, origin: float) -> 'Motion':
        """The same paths `scale` times slower about time `origin` [s]: the position at
        origin + scale (t - origin) is this motion's at t. Scaling every motion of a swarm alike
        keeps every pair's distances, only later."""
        return Motion(tuple((origin + scale * (start - origin), trajectory.time_scaled(scale))
                            for start, trajectory in self.pieces))

    def peak_speed_and_acceleration(self, step_s: float = 0.005) -> tuple:
        """([m/s], [m/s^2]) the highest speed and acceleration sampled every `step_s` [s]."""
        speed = acceleration = 0.0
        for _, trajectory in self.pieces:
            times = np.append(np.arange(0.0, trajectory.duration, step_s), trajectory.duration)
            speed = max(speed, float(np.linalg.norm(
                trajectory.evaluate(times, 1)[:, :POSITION_AXES], axis=1).max()))
            acceleration = max(acceleration, float(np.linalg.norm(
                trajectory.evaluate(times, 2)[:, :POSITION_AXES], axis=1).max()))
        return speed, acceleration

    def breakpoints(self, since: float, until: float) -> np.ndarray:
        """[s] every segment boundary and piece switch of the motion within [since, until]."""
        points = [self._starts]
        for (start, trajectory), end in zip(self.pieces, self._ends):
            inside = start + trajectory.breakpoints
            points.append(inside[inside <= end])
        points.append(self._ends[np.isfinite(self._ends)])
        everything = np.concatenate(points)
        return np.unique(everything[(everything >= since) & (everything <= until)])

    def speed_bounds(self, begins, ends) -> np.ndarray:
        """[m/s] an upper bound of the speed over each interval [begins[k], ends[k]], each of
        which lies within one segment of one piece (or in a wait or a hover: 0) -- the check
        samples every breakpoint, so its intervals do."""
        begins = np.asarray(begins, dtype=np.float64)
        middles = 0.5 * (begins + np.asarray(ends, dtype=np.float64))
        bounds = np.zeros(middles.size)
        index = self.piece_index(middles)
        for k, (start, trajectory) in enumerate(self.pieces):
            local = middles - start
            chosen = (index == k) & (local >= 0.0) & (local <= trajectory.duration)
            if chosen.any():
                per_segment = _speed_bounds(trajectory)
                bounds[chosen] = per_segment[trajectory.segment_index(local[chosen])]
        return bounds


_SPEED_BOUNDS: dict = {}


def _speed_bounds(trajectory: PiecewisePolynomial) -> np.ndarray:
    """Per segment, the Bernstein bound of the speed (cached by trajectory identity: a motion's
    trajectories are immutable, and the check asks for the same ones again and again)."""
    key = id(trajectory)
    cached = _SPEED_BOUNDS.get(key)
    if cached is None or cached[0] is not trajectory:
        if len(_SPEED_BOUNDS) > 4096:
            _SPEED_BOUNDS.clear()
        cached = (trajectory, derivative_bounds(trajectory, 1))
        _SPEED_BOUNDS[key] = cached
    return cached[1]
