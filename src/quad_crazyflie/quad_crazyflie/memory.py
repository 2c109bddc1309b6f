"""The high-level commander's trajectory memory, as the Crazyflie firmware lays it out.

The firmware (crtp_commander_high_level.c) keeps one 4096-byte array for uploaded trajectories.
An uncompressed trajectory is a run of `struct poly4d` pieces (pptraj.h): for each of x, y, z,
yaw, eight float32 coefficients, lowest order first (coefficient k multiplies tau^k, tau the
piece-local time [s]), then the float32 duration [s]; 33 little-endian float32, 132 bytes, so
at most 31 pieces fit. cflib's TrajectoryMemory writes exactly these bytes (Poly4D.pack), and
`define_trajectory(id, offset, n_pieces)` names a run of them; the firmware checks a memory
write against the 4096 bytes but never a definition's offset and piece count, which it trusts
when the trajectory starts: `check_definition` is the check it lacks.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from quad_model.polynomial import AXES_XYZ_YAW, PiecewisePolynomial

TRAJECTORY_MEMORY_BYTES = 4096   # trajectories_memory[] of crtp_commander_high_level.c
POLY4D_DEGREE = 7                # PP_DEGREE of pptraj.h
POLY4D_COEFFICIENTS = POLY4D_DEGREE + 1
POLY4D_AXES = len(AXES_XYZ_YAW)  # x, y, z, yaw, in this order
FLOAT32_BYTES = 4
POLY4D_BYTES = (POLY4D_AXES * POLY4D_COEFFICIENTS + 1) * FLOAT32_BYTES   # 132
MAX_PIECES = TRAJECTORY_MEMORY_BYTES // POLY4D_BYTES                     # 31
TRAJECTORY_IDS = 31              # NUM_TRAJECTORY_DEFINITIONS: ids 0..30
LITTLE_ENDIAN_FLOAT32 = np.dtype('<f4')


class TrajectoryMemoryError(ValueError):
    """A trajectory or a definition that the Crazyflie's trajectory memory cannot hold."""


@dataclasses.dataclass(frozen=True, eq=False)
class Poly4dPieces:
    """Pieces as the firmware holds them: float32.

    durations     [s] float32, shape (n,), each > 0
    coefficients  float32, shape (n, 4, 8): x, y, z [m/s^k], yaw [rad/s^k], lowest order first
    """

    durations: np.ndarray
    coefficients: np.ndarray

    def __post_init__(self):
        durations = np.array(self.durations, dtype=np.float32).reshape(-1)
        coefficients = np.array(self.coefficients, dtype=np.float32)
        if coefficients.shape != (durations.size, POLY4D_AXES, POLY4D_COEFFICIENTS):
            raise TrajectoryMemoryError(
                f'poly4d coefficients must have shape ({durations.size}, {POLY4D_AXES}, '
                f'{POLY4D_COEFFICIENTS}), got {coefficients.shape}')
        if durations.size == 0:
            raise TrajectoryMemoryError('a trajectory needs at least one piece')
        if not (np.all(np.isfinite(durations)) and np.all(np.isfinite(coefficients))):
            raise TrajectoryMemoryError('poly4d pieces must be finite in float32 (a value '
                                        'beyond 3.4e38 overflows)')
        if np.any(durations <= 0):
            raise TrajectoryMemoryError('every piece duration must be > 0 s in float32')
        durations.setflags(write=False)
        coefficients.setflags(write=False)
        object.__setattr__(self, 'durations', durations)
        object.__setattr__(self, 'coefficients', coefficients)

    @classmethod
    def of(cls, trajectory: PiecewisePolynomial) -> Poly4dPieces:
        """The pieces of a trajectory of order 7 (a missing yaw axis is zero), each value
        rounded to the nearest float32, as cflib's struct.pack('<f') rounds it."""
        if trajectory.order != POLY4D_DEGREE:
            raise TrajectoryMemoryError(f'a poly4d piece is of order {POLY4D_DEGREE}, this '
                                        f'trajectory has order {trajectory.order}')
        coefficients = np.zeros((trajectory.num_segments, POLY4D_AXES, POLY4D_COEFFICIENTS))
        axes = min(trajectory.num_axes, POLY4D_AXES)
        coefficients[:, :axes] = trajectory.coefficients[:, :axes]
        return cls(trajectory.segment_durations, coefficients)

    @property
    def count(self) -> int:
        return self.durations.size

    @property
    def size_bytes(self) -> int:
        return self.count * POLY4D_BYTES

    def as_trajectory(self) -> PiecewisePolynomial:
        """The float32 values back as a (float64) piecewise polynomial."""
        return PiecewisePolynomial(self.durations.astype(np.float64),
                                   self.coefficients.astype(np.float64))

    def to_bytes(self) -> bytes:
        """What cflib's TrajectoryMemory.write_data sends: each piece's 32 coefficients (x, y,
        z, yaw, lowest order first) then its duration, little-endian float32."""
        rows = np.concatenate([self.coefficients.reshape(self.count, -1),
                               self.durations[:, np.newaxis]], axis=1)
        return rows.astype(LITTLE_ENDIAN_FLOAT32).tobytes()

    @classmethod
    def from_bytes(cls, data: bytes) -> Poly4dPieces:
        """Pieces from the raw bytes of `to_bytes` (a whole number of 132-byte pieces)."""
        if len(data) == 0 or len(data) % POLY4D_BYTES:
            raise TrajectoryMemoryError(f'{len(data)} bytes are not a whole number of '
                                        f'{POLY4D_BYTES}-byte poly4d pieces')
        values_per_piece = POLY4D_BYTES // FLOAT32_BYTES
        rows = np.frombuffer(data, dtype=LITTLE_ENDIAN_FLOAT32).reshape(-1, values_per_piece)
        count = rows.shape[0]
        return cls(rows[:, -1], rows[:, :-1].reshape(count, POLY4D_AXES, POLY4D_COEFFICIENTS))


def check_fits(pieces: int, offset_bytes: int = 0) -> None:
    """TrajectoryMemoryError unless `pieces` poly4d pieces from `offset_bytes` fit the memory."""
    end = offset_bytes + pieces * POLY4D_BYTES
    if offset_bytes < 0 or end > TRAJECTORY_MEMORY_BYTES:
        raise TrajectoryMemoryError(
            f'{pieces} poly4d pieces ({pieces * POLY4D_BYTES} bytes) from byte {offset_bytes} '
            f'end at byte {end}, past the Crazyflie\'s {TRAJECTORY_MEMORY_BYTES}-byte '
            f'trajectory memory (at most {MAX_PIECES} pieces of {POLY4D_BYTES} bytes)')


def check_definition(trajectory_id: int, offset_bytes: int, pieces: int) -> None:
    """What `define_trajectory` would need to be safe: a valid id, at least one piece, and the
    pieces inside the memory (the firmware checks only the id)."""
    if not 0 <= trajectory_id < TRAJECTORY_IDS:
        raise TrajectoryMemoryError(f'trajectory id {trajectory_id} is not in 0..'
                                    f'{TRAJECTORY_IDS - 1}')
    if not 0 < pieces < 256:
        raise TrajectoryMemoryError(f'a definition holds 1..255 pieces (uint8), got {pieces}')
    check_fits(pieces, offset_bytes)
