"""A trajectory as a real Crazyflie flies it: the files to upload, and how well they fit.

Two exports, both of the same pieces:
- the uav_trajectories CSV (Crazyswarm2's `uav_trajectory.Trajectory.loadcsv`, cflib's
  examples): the header "Duration,x^0,...,x^7,y^0,...,yaw^7", then one row per piece:
  duration [s], then 8 coefficients each of x, y, z [m/s^k] and yaw [rad/s^k], lowest order
  first, written to the full float64 precision;
- the raw upload (`.poly4d`): the bytes cflib's TrajectoryMemory writes to the trajectory memory
  (memory.Poly4dPieces.to_bytes), 132 bytes a piece.

A one-segment trajectory is written as two pieces, its two halves (the same polynomial,
re-expanded about its midpoint): numpy.loadtxt returns a 1-D array for a one-row file, which
loadcsv cannot index (Crazyswarm2 issue #746). A trajectory of more than 31 pieces does not fit
the 4096-byte memory and is refused (PieceLimitError); quad-traj --max-pieces plans it into
fewer segments instead.

Each export reports its pieces and bytes against the memory, and the largest position error of
the float32 evaluation (pptraj.py: float32 coefficients and time, piece-local time, Horner)
against the exact (float64) trajectory, sampled at the firmware's evaluation times.
"""
from __future__ import annotations

import dataclasses
import math
import pathlib

import numpy as np

from quad_crazyflie.memory import (MAX_PIECES, POLY4D_AXES, POLY4D_BYTES, POLY4D_COEFFICIENTS,
                                   POLY4D_DEGREE, TRAJECTORY_MEMORY_BYTES, Poly4dPieces,
                                   TrajectoryMemoryError)
from quad_crazyflie.pptraj import piecewise_positions
from quad_model.polynomial import AXES_XYZ_YAW, PiecewisePolynomial

CSV_COLUMNS = 1 + POLY4D_AXES * POLY4D_COEFFICIENTS   # 33
# The high-level commander evaluates its trajectory at 100 Hz (RATE_HL_COMMANDER); the error
# figure samples every piece at least that densely, and at no fewer than this many points.
EVALUATION_RATE_HZ = 100.0
MIN_SAMPLES_PER_PIECE = 64


class PieceLimitError(TrajectoryMemoryError):
    """A trajectory with more pieces than the Crazyflie's trajectory memory holds."""


def csv_header() -> str:
    return ','.join(['Duration'] + [f'{axis}^{k}' for axis in AXES_XYZ_YAW
                                    for k in range(POLY4D_COEFFICIENTS)])


def _four_axes_of_order_7(trajectory: PiecewisePolynomial) -> PiecewisePolynomial:
    """x, y, z, yaw (a missing yaw zero) of order 7 (a lower order padded with zeros)."""
    if trajectory.order > POLY4D_DEGREE:
        raise TrajectoryMemoryError(f'a Crazyflie piece is of order {POLY4D_DEGREE} at most, '
                                    f'this trajectory has order {trajectory.order}')
    coefficients = np.zeros((trajectory.num_segments, POLY4D_AXES, POLY4D_COEFFICIENTS))
    axes = min(trajectory.num_axes, POLY4D_AXES)
    coefficients[:, :axes, :trajectory.order + 1] = trajectory.coefficients[:, :axes]
    return PiecewisePolynomial(trajectory.segment_durations, coefficients)


def shifted_coefficients(coefficients: np.ndarray, offset: float) -> np.ndarray:
    """The coefficients of p(tau + offset) (last axis lowest order first): the Taylor
    expansion about `offset`, c'_k = sum_{j >= k} binom(j, k) offset^(j - k) c_j."""
    order = coefficients.shape[-1] - 1
    shifted = np.zeros_like(coefficients)
    for k in range(order + 1):
        for j in range(k, order + 1):
            shifted[..., k] += math.comb(j, k) * offset ** (j - k) * coefficients[..., j]
    return shifted


def halved(trajectory: PiecewisePolynomial) -> PiecewisePolynomial:
    """A one-segment trajectory as its two equal halves (the same polynomial)."""
    half = trajectory.segment_durations[0] / 2.0
    first = trajectory.coefficients[0]
    second = shifted_coefficients(first, half)
    return PiecewisePolynomial([half, half], np.stack([first, second]))


def crazyflie_pieces(trajectory: PiecewisePolynomial) -> PiecewisePolynomial:
    """The pieces to upload (float64): x, y, z, yaw of order 7, a lone segment as two
    halves; PieceLimitError if there are more than the memory holds."""
    pieces = _four_axes_of_order_7(trajectory)
    if pieces.num_segments == 1:
        pieces = halved(pieces)
    check_piece_count(pieces.num_segments)
    return pieces


def check_piece_count(count: int) -> None:
    if count > MAX_PIECES:
        raise PieceLimitError(
            f'the trajectory needs {count} pieces ({count * POLY4D_BYTES} bytes), but the '
            f'Crazyflie\'s {TRAJECTORY_MEMORY_BYTES}-byte trajectory memory holds at most '
            f'{MAX_PIECES} pieces of {POLY4D_BYTES} bytes (plan it into fewer segments: '
            'quad-traj --max-pieces)')


def sample_times(trajectory: PiecewisePolynomial) -> np.ndarray:
    """[s] float64 times covering every segment at EVALUATION_RATE_HZ or denser, both ends of
    each segment included."""
    times = []
    for start, duration in zip(trajectory.breakpoints[:-1], trajectory.segment_durations):
        count = max(MIN_SAMPLES_PER_PIECE, int(math.ceil(duration * EVALUATION_RATE_HZ)) + 1)
        times.append(start + np.linspace(0.0, duration, count))
    return np.concatenate(times)


def float32_position_error(trajectory: PiecewisePolynomial, pieces: Poly4dPieces) -> float:
    """[m] the largest distance between the firmware's float32 evaluation of `pieces` (at the
    float32 time) and the exact `trajectory` (at the exact time), over sample_times."""
    times = sample_times(trajectory)
    exact = trajectory.evaluate(times)[:, :3]
    firmware = piecewise_positions(pieces, times.astype(np.float32)).astype(np.float64)
    return float(np.max(np.linalg.norm(firmware - exact, axis=1)))


@dataclasses.dataclass(frozen=True)
class ExportReport:
    """What an export puts into the trajectory memory, and how exactly the vehicle flies it.

    pieces                 poly4d pieces uploaded (a lone segment counts two)
    size_bytes             [B] pieces * 132
    memory_bytes           [B] the trajectory memory, 4096
    max_pieces             31
    duration_s             [s] the trajectory's duration
    max_position_error_m   [m] float32 evaluation against the exact trajectory
    samples                evaluation times the error was taken over
    """

    pieces: int
    size_bytes: int
    memory_bytes: int
    max_pieces: int
    duration_s: float
    max_position_error_m: float
    samples: int

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)


@dataclasses.dataclass(frozen=True, eq=False)
class CrazyflieExport:
    """A trajectory's pieces for a Crazyflie, in float64 (the CSV) and float32 (the upload)."""

    trajectory: PiecewisePolynomial
    pieces: PiecewisePolynomial
    float32_pieces: Poly4dPieces

    @classmethod
    def of(cls, trajectory: PiecewisePolynomial) -> CrazyflieExport:
        pieces = crazyflie_pieces(trajectory)
        return cls(trajectory, pieces, Poly4dPieces.of(pieces))

    def report(self) -> ExportReport:
        return ExportReport(
            pieces=self.float32_pieces.count, size_bytes=self.float32_pieces.size_bytes,
            memory_bytes=TRAJECTORY_MEMORY_BYTES, max_pieces=MAX_PIECES,
            duration_s=self.trajectory.duration,
            max_position_error_m=float32_position_error(self.trajectory, self.float32_pieces),
            samples=int(sample_times(self.trajectory).size))

    def csv_text(self) -> str:
        rows = np.column_stack([self.pieces.segment_durations,
                                self.pieces.coefficients.reshape(self.pieces.num_segments, -1)])
        lines = [csv_header()] + [','.join(repr(float(v)) for v in row) for row in rows]
        return '\n'.join(lines) + '\n'

    def write_csv(self, path) -> None:
        pathlib.Path(path).write_text(self.csv_text())

    def write_poly4d(self, path) -> None:
        pathlib.Path(path).write_bytes(self.float32_pieces.to_bytes())


def write_uav_csv(path, trajectory: PiecewisePolynomial) -> ExportReport:
    """Write the uav_trajectories CSV of `trajectory`; its report."""
    export = CrazyflieExport.of(trajectory)
    export.write_csv(path)
    return export.report()


def read_uav_csv(path) -> PiecewisePolynomial:
    """A uav_trajectories CSV back as a four-axis trajectory of order 7 (header skipped)."""
    try:
        rows = np.loadtxt(path, delimiter=',', skiprows=1, ndmin=2)
    except (OSError, ValueError) as error:
        raise TrajectoryMemoryError(f'{path}: not a uav_trajectories CSV: {error}') from None
    if rows.shape[0] == 0 or rows.shape[1] != CSV_COLUMNS:
        raise TrajectoryMemoryError(f'{path}: expected rows of {CSV_COLUMNS} columns, got '
                                    f'{rows.shape[0]} rows of {rows.shape[1]}')
    try:
        return PiecewisePolynomial(rows[:, 0], rows[:, 1:].reshape(
            rows.shape[0], POLY4D_AXES, POLY4D_COEFFICIENTS))
    except ValueError as error:
        raise TrajectoryMemoryError(f'{path}: {error}') from None


def read_poly4d(path) -> Poly4dPieces:
    """The pieces of a raw upload file (`.poly4d`)."""
    try:
        data = pathlib.Path(path).read_bytes()
    except OSError as error:
        raise TrajectoryMemoryError(f'{path}: cannot read: {error.strerror}') from None
    try:
        return Poly4dPieces.from_bytes(data)
    except TrajectoryMemoryError as error:
        raise TrajectoryMemoryError(f'{path}: {error}') from None
