"""Flying an exported trajectory on a real Crazyflie through cflib (what quad-cf fly does).

The sequence, as cflib's own autonomous_sequence_high_level example flies one: write the pieces
into the trajectory memory (cflib's TrajectoryMemory packs each as Poly4D: 132 bytes), define
the trajectory, arm, take off to the hover height, (absolute trajectories: go to the
trajectory's first point, so the setpoint does not jump), start it (relative: shifted to start
where the vehicle hovers), wait for its end, land, stop. Any exception or Ctrl-C after arming
sends the emergency stop (the motors stop at once), then re-raises.

Everything that can be checked without a radio is checked before the first packet
(`FlightPlan.check`): the pieces fit the memory from the offset, the id is valid, the
timescale, heights and durations are positive, and this cflib can send what is asked (relative
yaw needs the start_trajectory of cflib 0.1.29 or later). cflib is used only through the
Crazyflie object handed in, so a test (or quad-cf --dry-run) hands in a recorder.
"""
from __future__ import annotations

import dataclasses
import inspect
import math
import typing

import numpy as np

from quad_crazyflie.memory import (MAX_PIECES, POLY4D_BYTES, Poly4dPieces,
                                   TrajectoryMemoryError, check_definition)

# [s] a pause after each phase before the next command, beyond its own duration, so that the
# vehicle has settled (the cflib example waits one second after takeoff)
SETTLE_S = 1.0


class FlightError(RuntimeError):
    """A flight that cannot be flown, or that the Crazyflie refused."""


@dataclasses.dataclass(frozen=True)
class FlightPlan:
    """What quad-cf flies.

    pieces               the trajectory's pieces (float64 values, packed to float32 by cflib)
    trajectory_id        0..30
    piece_offset         where in the memory the pieces go, in pieces (0..30)
    timescale            > 1: slower
    relative             shift the trajectory to start at the hover point (else absolute)
    relative_yaw         also turn it to the hover yaw (cflib >= 0.1.29)
    reversed             fly it backwards from its end
    height_m             [m] takeoff height
    takeoff_duration_s   [s]
    land_height_m        [m] the landing's target height
    land_duration_s      [s]
    approach_duration_s  [s] the go_to to an absolute trajectory's first point (choose it for
                         the distance from the takeoff spot: about 0.5 m/s is gentle)
    """

    durations: np.ndarray
    coefficients: np.ndarray
    trajectory_id: int = 1
    piece_offset: int = 0
    timescale: float = 1.0
    relative: bool = True
    relative_yaw: bool = False
    reversed: bool = False
    height_m: float = 1.0
    takeoff_duration_s: float = 2.0
    land_height_m: float = 0.0
    land_duration_s: float = 2.0
    approach_duration_s: float = 3.0

    @property
    def pieces(self) -> int:
        return int(np.asarray(self.durations).size)

    @property
    def offset_bytes(self) -> int:
        return self.piece_offset * POLY4D_BYTES

    @property
    def trajectory_duration_s(self) -> float:
        return float(np.sum(self.durations)) * self.timescale

    def first_point(self) -> tuple:
        """([x, y, z] [m], yaw [rad]) where the trajectory starts (its end when reversed)."""
        if self.reversed:
            coefficients, tau = self.coefficients[-1], float(self.durations[-1])
        else:
            coefficients, tau = self.coefficients[0], 0.0
        values = np.polynomial.polynomial.polyval(tau, coefficients.T)
        return [float(v) for v in values[:3]], float(values[3])

    def check(self) -> None:
        """FlightError naming the first thing that cannot be flown."""
        try:
            Poly4dPieces(self.durations, self.coefficients)
            if self.pieces > MAX_PIECES:
                raise TrajectoryMemoryError(f'{self.pieces} pieces: the memory holds at most '
                                            f'{MAX_PIECES}')
            check_definition(self.trajectory_id, self.offset_bytes, self.pieces)
        except TrajectoryMemoryError as error:
            raise FlightError(str(error)) from None
        for name in ('timescale', 'height_m', 'takeoff_duration_s', 'land_duration_s',
                     'approach_duration_s'):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise FlightError(f'{name} must be a finite number > 0, got {value}')
        if not (math.isfinite(self.land_height_m) and 0 <= self.land_height_m < self.height_m):
            raise FlightError(f'land_height_m must be in [0, height_m), got {self.land_height_m}')
        if self.relative_yaw and not self.relative:
            raise FlightError('relative yaw needs a relative trajectory')


def start_trajectory_style(high_level_commander) -> str:
    """'relative_position' for cflib 0.1.29 and later (start_trajectory(id, time_scale,
    relative_position, relative_yaw, reversed, group_mask)), 'relative' before
    (start_trajectory(id, time_scale, relative, reversed, group_mask))."""
    parameters = inspect.signature(high_level_commander.start_trajectory).parameters
    if 'relative_position' in parameters:
        return 'relative_position'
    if 'relative' in parameters:
        return 'relative'
    raise FlightError('this cflib\'s start_trajectory takes neither relative_position nor '
                      f'relative: {list(parameters)}')


def start_trajectory(high_level_commander, plan: FlightPlan) -> None:
    style = start_trajectory_style(high_level_commander)
    if style == 'relative_position':
        high_level_commander.start_trajectory(plan.trajectory_id, time_scale=plan.timescale,
                                              relative_position=plan.relative,
                                              relative_yaw=plan.relative_yaw,
                                              reversed=plan.reversed)
    elif plan.relative_yaw:
        raise FlightError('relative yaw needs cflib 0.1.29 or later (its start_trajectory '
                          'has relative_yaw)')
    else:
        high_level_commander.start_trajectory(plan.trajectory_id, time_scale=plan.timescale,
                                              relative=plan.relative, reversed=plan.reversed)


def check_cflib(crazyflie, plan: FlightPlan) -> None:
    """FlightError if this cflib cannot send what the plan asks."""
    if start_trajectory_style(crazyflie.high_level_commander) == 'relative' and \
            plan.relative_yaw:
        raise FlightError('relative yaw needs cflib 0.1.29 or later (its start_trajectory '
                          'has relative_yaw)')


def upload(crazyflie, plan: FlightPlan) -> None:
    """Write the pieces (cflib packs them) and define the trajectory."""
    from cflib.crazyflie.mem import MemoryElement, Poly4D
    memories = crazyflie.mem.get_mems(MemoryElement.TYPE_TRAJ)
    if not memories:
        raise FlightError('this Crazyflie has no trajectory memory (firmware without the '
                          'high-level commander?)')
    memory = memories[0]
    memory.trajectory = [
        Poly4D(float(duration), *[Poly4D.Poly([float(c) for c in axis]) for axis in piece])
        for duration, piece in zip(plan.durations, plan.coefficients)]
    if not memory.write_data_sync(start_addr=plan.offset_bytes):
        raise FlightError(f'the trajectory memory write of {plan.pieces * POLY4D_BYTES} bytes '
                          f'at byte {plan.offset_bytes} failed')
    crazyflie.high_level_commander.define_trajectory(plan.trajectory_id, plan.offset_bytes,
                                                     plan.pieces)


def arm(crazyflie, armed: bool) -> None:
    """The arming request, through the supervisor (cflib >= 0.1.31) or the platform."""
    supervisor = getattr(crazyflie, 'supervisor', None)
    if supervisor is not None and hasattr(supervisor, 'send_arming_request'):
        supervisor.send_arming_request(armed)
    else:
        crazyflie.platform.send_arming_request(armed)


def emergency_stop(crazyflie) -> None:
    """Stop the motors now (supervisor, else the localization service's emergency stop)."""
    supervisor = getattr(crazyflie, 'supervisor', None)
    if supervisor is not None and hasattr(supervisor, 'send_emergency_stop'):
        supervisor.send_emergency_stop()
    else:
        crazyflie.localization.send_emergency_stop()


def fly(crazyflie, plan: FlightPlan, wait: typing.Callable[[float], None],
        report: typing.Callable[[str], None] = lambda line: None) -> None:
    """Fly `plan` on `crazyflie` (a cflib Crazyflie, connected); `wait(seconds)` sleeps."""
    plan.check()
    check_cflib(crazyflie, plan)
    commander = crazyflie.high_level_commander
    upload(crazyflie, plan)
    report(f'uploaded {plan.pieces} pieces ({plan.pieces * POLY4D_BYTES} bytes) at byte '
           f'{plan.offset_bytes} as trajectory {plan.trajectory_id}')
    arm(crazyflie, True)
    try:
        wait(SETTLE_S)
        # yaw=None: keep the current yaw (cflib's default, 0.0, would turn to the map's x)
        commander.takeoff(plan.height_m, plan.takeoff_duration_s, yaw=None)
        report(f'take off to {plan.height_m:g} m')
        wait(plan.takeoff_duration_s + SETTLE_S)
        if not plan.relative:
            position, yaw = plan.first_point()
            commander.go_to(*position, yaw, plan.approach_duration_s)
            report(f'go to the trajectory\'s start {position}')
            wait(plan.approach_duration_s + SETTLE_S)
        start_trajectory(commander, plan)
        report(f'start trajectory {plan.trajectory_id} ({plan.trajectory_duration_s:g} s)')
        wait(plan.trajectory_duration_s + SETTLE_S)
        commander.land(plan.land_height_m, plan.land_duration_s, yaw=None)
        report('land')
        wait(plan.land_duration_s + SETTLE_S)
        commander.stop()
        arm(crazyflie, False)
    except BaseException:
        emergency_stop(crazyflie)
        report('emergency stop sent: the motors are off')
        raise
