"""The Crazyflie firmware's high-level commander as a pure core a simulator can step.

It follows crtp_commander_high_level.c, planner.c and commander.c:
- The planner is IDLE (motors off: the firmware's null setpoint), FLYING or LANDING. While it
  is IDLE, the last setpoint follows the state estimate, so that the next plan starts from the
  vehicle; while it flies, the last setpoint is the one it gave.
- `takeoff` (only from IDLE) and `land` (unless already landing) plan one rest-to-rest
  7th-order piece from the last setpoint to the height over the duration, keeping x and y;
  `go_to` one from the current setpoint (position, velocity, acceleration and yaw rate when
  flying; position, velocity and yaw with zero acceleration when idle) to an absolute or a
  relative target at rest, turning the shorter way. A landing that ends goes IDLE.
- `write_memory` writes raw bytes into the 4096-byte trajectory memory (refused past its end,
  as the firmware refuses the memory write); `define_trajectory` names `pieces` poly4d pieces at
  a byte offset, refused when they would run past the memory (the firmware does not check, and
  would read past it); `upload_trajectory` does both, as Crazyswarm2's upload does.
- `start_trajectory` runs a defined trajectory from now, `timescale` times slower, `reversed`
  from its end, and `relative` shifted to start at the current setpoint (plan_start_trajectory:
  the shift is the setpoint minus the trajectory's first point; with `relative_yaw` also turned
  by the shortest angle from its first yaw to the setpoint's, about the map's origin before the
  shift, exactly as the firmware does it). After its end it holds the last point.
- A streaming setpoint (cmd_full_state, cmd_position) takes over and stops the planner; after
  `notify_setpoints_stop` the commander is in charge again, its last setpoint the state
  estimate of that moment: IDLE (motors off) until the next high-level command, as on the
  vehicle, unless a command came after the last streaming setpoint.
Times are the firmware clock [s] (float32, as usecTimestamp() / 1e6 becomes). Every command
takes the firmware's group mask: 0 addresses all, else it applies only if it shares a bit with
the commander's `group_mask`. Deviations from the firmware, on purpose: a refused command raises
CommandRefused naming why (the firmware answers an error code, or silently ignores an undefined
trajectory), and a trajectory's pieces are read from the memory when it starts (the firmware
reads them live); compressed trajectories, spirals and the streaming setpoints' watchdog
timeouts are not modelled.
"""
from __future__ import annotations

import dataclasses
import enum
import typing

import numpy as np

from quad_crazyflie.memory import (MAX_PIECES, POLY4D_BYTES, TRAJECTORY_MEMORY_BYTES,
                                   Poly4dPieces, TrajectoryMemoryError, check_definition)
from quad_crazyflie.planner import plan_7th_order_no_jerk, rest_to_rest, turned_yaw
from quad_crazyflie.pptraj import (F32, PiecewiseTrajectory, TrajectoryPoint, normalize_radians,
                                   piecewise_eval, piecewise_eval_reversed,
                                   shortest_signed_angle)
from quad_model.rotations import heading_of
from quad_model.state import VehicleState

ALL_GROUPS = 0


class CommandRefused(ValueError):
    """A high-level command the commander does not carry out, and why."""


class PlannerState(enum.Enum):
    IDLE = 'idle'          # TRAJECTORY_STATE_IDLE: motors off until a command
    FLYING = 'flying'
    LANDING = 'landing'


class SetpointSource(enum.Enum):
    HIGH_LEVEL = 'high_level'   # the planner's trajectory
    STREAMING = 'streaming'     # the last streaming setpoint
    MOTORS_OFF = 'motors_off'   # the firmware's null setpoint: the controller cuts power


@dataclasses.dataclass(frozen=True)
class EstimatedState:
    """What the firmware's state estimate tells the commander: position [m] (3,), velocity
    [m/s] (3,), both in the world frame, and yaw [rad]."""

    position: np.ndarray
    velocity: np.ndarray
    yaw: float

    @classmethod
    def of(cls, state: VehicleState) -> EstimatedState:
        return cls(state.position, state.velocity, heading_of(state.orientation))


@dataclasses.dataclass(frozen=True)
class Setpoint:
    """The commander's output at one time: `point` (float32 flat outputs) unless the motors are
    off (then None)."""

    source: SetpointSource
    point: typing.Optional[TrajectoryPoint]


@dataclasses.dataclass(frozen=True)
class _Definition:
    offset_bytes: int
    pieces: int


def _vector(value, name: str) -> np.ndarray:
    vector = np.asarray(value, dtype=np.float64).reshape(-1)
    if vector.size != 3 or not np.all(np.isfinite(vector)):
        raise CommandRefused(f'{name} must be 3 finite numbers, got {value!r}')
    return vector.astype(F32)


def _positive(value, name: str) -> np.float32:
    if not (np.isfinite(value) and F32(value) > 0):
        raise CommandRefused(f'{name} must be a finite number > 0, got {value!r}')
    return F32(value)


def _finite(value, name: str) -> np.float32:
    if not np.isfinite(value):
        raise CommandRefused(f'{name} must be finite, got {value!r}')
    return F32(value)


class HighLevelCommander:
    """One Crazyflie's high-level commander (see the module docstring)."""

    def __init__(self, group_mask: int = ALL_GROUPS):
        self.group_mask = int(group_mask)
        self.memory = bytearray(TRAJECTORY_MEMORY_BYTES)
        self._definitions: dict = {}
        self.state = PlannerState.IDLE
        self._trajectory: typing.Optional[PiecewiseTrajectory] = None
        self._reversed = False
        self._streaming: typing.Optional[TrajectoryPoint] = None
        zero = np.zeros(3, dtype=F32)
        self._last = TrajectoryPoint(zero, zero, zero, zero, zero, F32(0.0))

    # --- the setpoint -------------------------------------------------------------------

    def step(self, time_s: float, estimate: EstimatedState) -> Setpoint:
        """The setpoint at `time_s` given the state estimate (crtpCommanderHighLevelGetSetpoint
        and the commander's priorities)."""
        point = self._current(time_s)
        if self.state is PlannerState.IDLE:
            # a landing that has just ended is idle already: motors off from this step on
            point = None
        if point is None:
            self._follow(estimate)
        else:
            self._last = point
        if self._streaming is not None:
            # the streaming setpoint's priority is above the high-level commander's
            return Setpoint(SetpointSource.STREAMING, self._streaming)
        if point is None:
            return Setpoint(SetpointSource.MOTORS_OFF, None)
        return Setpoint(SetpointSource.HIGH_LEVEL, point)

    def _current(self, time_s) -> typing.Optional[TrajectoryPoint]:
        """plan_current_goal: the planned point, or None when idle (a landing that has ended
        goes idle first, and still gives its last point: go_to starts from it)."""
        if self.state is PlannerState.IDLE or self._trajectory is None:
            return None
        if self.state is PlannerState.LANDING and self._trajectory.is_finished(time_s):
            self.state = PlannerState.IDLE
        evaluate = piecewise_eval_reversed if self._reversed else piecewise_eval
        return evaluate(self._trajectory, time_s)

    def _follow(self, estimate: EstimatedState) -> None:
        zero = np.zeros(3, dtype=F32)
        self._last = TrajectoryPoint(_vector(estimate.position, 'the estimated position'),
                                     _vector(estimate.velocity, 'the estimated velocity'),
                                     zero, zero, zero, _finite(estimate.yaw, 'the estimated yaw'))

    @property
    def last_setpoint(self) -> TrajectoryPoint:
        """The last setpoint given (or, while idle, the last state estimate)."""
        return self._last

    def _addressed(self, group_mask: int) -> bool:
        return group_mask == ALL_GROUPS or bool(group_mask & self.group_mask)

    # --- takeoff, land, go_to -----------------------------------------------------------

    def takeoff(self, height_m: float, duration_s: float, time_s: float,
                yaw: typing.Optional[float] = None, group_mask: int = ALL_GROUPS) -> None:
        """Rise from the last setpoint to `height_m` [m] (absolute) in `duration_s`, turning
        to `yaw` [rad] (None: keep the current yaw). Only from IDLE."""
        if not self._addressed(group_mask):
            return
        if self.state is not PlannerState.IDLE:
            raise CommandRefused(f'takeoff refused: the planner is {self.state.value}, and '
                                 'the firmware takes off only from idle')
        self._plan_vertical(height_m, duration_s, time_s, yaw, PlannerState.FLYING)

    def land(self, height_m: float, duration_s: float, time_s: float,
             yaw: typing.Optional[float] = None, group_mask: int = ALL_GROUPS) -> None:
        """Descend from the last setpoint to `height_m` [m] (absolute) in `duration_s`, then
        go idle (motors off). Refused while already landing."""
        if not self._addressed(group_mask):
            return
        if self.state is PlannerState.LANDING:
            raise CommandRefused('land refused: already landing')
        self._plan_vertical(height_m, duration_s, time_s, yaw, PlannerState.LANDING)

    def _plan_vertical(self, height_m, duration_s, time_s, yaw, state: PlannerState) -> None:
        duration = _positive(duration_s, 'duration_s')
        height = _finite(height_m, 'height_m')
        last = self._last
        target_yaw = last.yaw if yaw is None else _finite(yaw, 'yaw')
        target = last.position.copy()
        target[2] = height
        pieces = rest_to_rest(duration, last.position, last.yaw, target, target_yaw)
        self._fly(pieces, time_s, state)

    def go_to(self, position, yaw: float, duration_s: float, time_s: float,
              relative: bool = False, linear: bool = False,
              group_mask: int = ALL_GROUPS) -> None:
        """To `position` [m] and `yaw` [rad] (relative: added to the current setpoint's) in
        `duration_s`, arriving at rest (plan_go_to_from; linear: constant velocity)."""
        if not self._addressed(group_mask):
            return
        duration = _positive(duration_s, 'duration_s')
        target = _vector(position, 'position')
        target_yaw = _finite(yaw, 'yaw')
        flying = self.state is not PlannerState.IDLE
        current = self._current(time_s) if flying else self._at_rest_of_last()
        if relative:
            target = target + current.position
            target_yaw = F32(target_yaw + current.yaw)
        start_yaw, goal_yaw = turned_yaw(current.yaw, target_yaw)
        if linear:
            velocity = (target + -current.position) * (F32(1.0) / duration)
            yaw_rate = shortest_signed_angle(start_yaw, normalize_radians(target_yaw)) / duration
            zero = np.zeros(3, dtype=F32)
            pieces = plan_7th_order_no_jerk(duration, current.position, start_yaw, velocity,
                                            yaw_rate, zero, target, goal_yaw, velocity,
                                            yaw_rate, zero)
        else:
            zero = np.zeros(3, dtype=F32)
            pieces = plan_7th_order_no_jerk(duration, current.position, start_yaw,
                                            current.velocity, current.omega[2],
                                            current.acceleration, target, goal_yaw, zero, 0.0,
                                            zero)
        self._fly(pieces, time_s, PlannerState.FLYING)

    def _at_rest_of_last(self) -> TrajectoryPoint:
        """go_to's start when idle: the last position, velocity and yaw, no acceleration or
        rates (the static traj_eval of crtp_commander_high_level.c)."""
        zero = np.zeros(3, dtype=F32)
        return TrajectoryPoint(self._last.position, self._last.velocity, zero, zero, zero,
                               self._last.yaw)

    def _fly(self, pieces: Poly4dPieces, time_s, state: PlannerState) -> None:
        self._trajectory = PiecewiseTrajectory(pieces, F32(time_s))
        self._reversed = False
        self.state = state

    def stop(self, group_mask: int = ALL_GROUPS) -> None:
        """plan_stop: idle, motors off."""
        if self._addressed(group_mask):
            self.state = PlannerState.IDLE

    # --- trajectory memory --------------------------------------------------------------

    def write_memory(self, offset_bytes: int, data: bytes) -> None:
        """A memory write (cflib's TrajectoryMemory.write_data), refused past the memory."""
        end = int(offset_bytes) + len(data)
        if offset_bytes < 0 or end > TRAJECTORY_MEMORY_BYTES:
            raise CommandRefused(f'trajectory memory write of {len(data)} bytes at byte '
                                 f'{offset_bytes} ends at byte {end}, past the '
                                 f'{TRAJECTORY_MEMORY_BYTES}-byte memory')
        self.memory[offset_bytes:end] = data

    def define_trajectory(self, trajectory_id: int, offset_bytes: int, pieces: int) -> None:
        """Name `pieces` poly4d pieces from `offset_bytes` as trajectory `trajectory_id`."""
        try:
            check_definition(trajectory_id, offset_bytes, pieces)
        except TrajectoryMemoryError as error:
            raise CommandRefused(f'define_trajectory refused: {error}') from None
        self._definitions[trajectory_id] = _Definition(int(offset_bytes), int(pieces))

    def upload_trajectory(self, trajectory_id: int, piece_offset: int,
                          pieces: Poly4dPieces) -> None:
        """Write `pieces` at piece `piece_offset` and define them (Crazyswarm2's
        upload_trajectory); refused whole when they do not fit (at most 31 pieces)."""
        if piece_offset < 0 or piece_offset + pieces.count > MAX_PIECES:
            raise CommandRefused(
                f'upload refused: {pieces.count} pieces from piece {piece_offset} do not fit '
                f'the {TRAJECTORY_MEMORY_BYTES}-byte trajectory memory ({MAX_PIECES} pieces '
                f'of {POLY4D_BYTES} bytes)')
        offset = piece_offset * POLY4D_BYTES
        self.define_trajectory(trajectory_id, offset, pieces.count)
        self.write_memory(offset, pieces.to_bytes())

    def _defined_pieces(self, trajectory_id: int) -> Poly4dPieces:
        definition = self._definitions.get(trajectory_id)
        if definition is None:
            raise CommandRefused(f'start_trajectory refused: trajectory {trajectory_id} is not '
                                 'defined')
        end = definition.offset_bytes + definition.pieces * POLY4D_BYTES
        try:
            return Poly4dPieces.from_bytes(bytes(self.memory[definition.offset_bytes:end]))
        except TrajectoryMemoryError as error:
            raise CommandRefused(f'start_trajectory refused: trajectory {trajectory_id}: '
                                 f'{error}') from None

    def start_trajectory(self, trajectory_id: int, time_s: float, timescale: float = 1.0,
                         reversed: bool = False, relative: bool = False,
                         relative_yaw: bool = False, group_mask: int = ALL_GROUPS) -> None:
        """Run a defined trajectory from `time_s` (see the module docstring)."""
        if not self._addressed(group_mask):
            return
        scale = _positive(timescale, 'timescale')
        trajectory = PiecewiseTrajectory(self._defined_pieces(trajectory_id), F32(time_s),
                                         scale)
        if relative:
            trajectory = self._relative(trajectory, reversed, relative_yaw)
        self._trajectory = trajectory
        self._reversed = bool(reversed)
        self.state = PlannerState.FLYING

    def _relative(self, trajectory: PiecewiseTrajectory, reversed_: bool,
                  relative_yaw: bool) -> PiecewiseTrajectory:
        evaluate = piecewise_eval_reversed if reversed_ else piecewise_eval
        first = evaluate(trajectory, trajectory.start_time)
        shift = self._last.position + -first.position
        shift_yaw = F32(0.0)
        if relative_yaw:
            shift_yaw = shortest_signed_angle(normalize_radians(first.yaw),
                                              normalize_radians(self._last.yaw))
        return dataclasses.replace(trajectory, shift=shift, shift_yaw=shift_yaw)

    # --- streaming setpoints ------------------------------------------------------------

    def stream(self, point: TrajectoryPoint) -> None:
        """A streaming setpoint: it takes over and stops the planner (commanderSetSetpoint
        with a priority above the high-level commander's)."""
        self._streaming = point
        self.state = PlannerState.IDLE

    @property
    def streaming(self) -> bool:
        return self._streaming is not None

    def notify_setpoints_stop(self, estimate: EstimatedState) -> None:
        """commanderRelaxPriority: the high-level commander is in charge again, its last
        setpoint the state estimate now (the planner stays as it is: idle, unless a command
        came after the last streaming setpoint)."""
        self._streaming = None
        self._follow(estimate)


def streaming_point(position, velocity=(0, 0, 0), acceleration=(0, 0, 0), yaw=0.0,
                    omega=(0, 0, 0)) -> TrajectoryPoint:
    """A streaming setpoint (cmd_full_state; cmd_position gives only position and yaw)."""
    return TrajectoryPoint(_vector(position, 'position'), _vector(velocity, 'velocity'),
                           _vector(acceleration, 'acceleration'), np.zeros(3, dtype=F32),
                           _vector(omega, 'omega'), _finite(yaw, 'yaw'))
