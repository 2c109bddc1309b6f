"""The simulator node's control-period loop without ROS: held command, counters, status text.

The node (quad_sim.node) decides *when* a period ends (a command arrived, a real-time tick) and
publishes; this class decides *what* happens: which command is applied (the last one while it is
fresh, else the vehicle's failsafe: quad_sim.failsafe), what is counted, when a reset takes
effect, and what the status says. Pure, so the lock-step rules are unit-tested without a ROS
graph.
"""
from __future__ import annotations

import dataclasses
import enum

from quad_model.state import VehicleState
from quad_sim.failsafe import CommanderWatchdog, FailsafeConfig, FailsafeStage
from quad_sim.sensors import OdometrySensor
from quad_sim.simulator import QuadrotorSimulator, StepResult
from quad_sim.wind import Wind
from quad_world.updates import LiveWorld, WorldUpdateError


class SimPhase(str, enum.Enum):
    IDLE = 'idle'        # no period simulated yet
    RUNNING = 'running'
    CRASHED = 'crashed'  # frozen until a reset


class SimMode(str, enum.Enum):
    LOCK_STEP = 'lock_step'
    REAL_TIME = 'real_time'


@dataclasses.dataclass(frozen=True)
class SimReport:
    """What /sim/status says (quad_sim.conversions.sim_status_msg builds the message)."""

    phase: SimPhase
    mode: SimMode
    on_ground: bool
    message: str
    time_ns: int               # [ns] sim time
    steps: int                 # control periods simulated
    command_timeouts: int      # periods that ran without a new command (real time)
    real_time_factor: float    # sim time / wall time since the first period
    failsafe: FailsafeStage = FailsafeStage.OFF
    command_age_s: float = 0.0  # [s of sim time] since the last command was applied
    failsafe_activations: int = 0  # times the failsafe took over (levelling began)


class SimLoop:
    """Advances a QuadrotorSimulator one control period at a time.

    `initial_state` is where `reset` puts the vehicle. A reset requested while running takes
    effect at the end of the current period, so that lock-step stays deterministic: the command
    for the published state is still applied to that state. The sim clock never goes back.
    `wind` (None: calm) gives the wind of each period; `sensor` (None: exact) turns the true
    state into the published measurement (`measured_rigid_body`); `failsafe` says when the
    vehicle's own failsafe replaces a command that stopped coming.
    """

    def __init__(self, simulator: QuadrotorSimulator, control_period_ns: int, mode: SimMode,
                 initial_state: VehicleState, wind: Wind | None = None,
                 sensor: OdometrySensor | None = None, world=None,
                 failsafe: FailsafeConfig = FailsafeConfig()):
        if control_period_ns <= 0:
            raise ValueError(f'control period must be > 0 ns, got {control_period_ns}')
        self.simulator = simulator
        self.period_ns = int(control_period_ns)
        self._period_s = self.period_ns * 1e-9
        self.mode = SimMode(mode)
        self.initial_state = initial_state.copy()
        self.wind = wind
        self.sensor = sensor
        self.world = None if world is None else LiveWorld(world)
        self.held_command = tuple(float(v) for v in initial_state.rotor_speeds)
        self.steps = 0
        self.command_timeouts = 0
        self.ignored_commands = 0
        self.watchdog = CommanderWatchdog(failsafe, simulator.params)
        self.failsafe = FailsafeStage.OFF
        self.failsafe_activations = 0
        self._command_ns = simulator.time_ns  # [ns] sim time the last command took effect
        self._reset_pending = False
        self._message = 'waiting to start'
        self._changed = True
        self._last_on_ground = simulator.on_ground
        self._last_crashed = simulator.crashed

    @property
    def time_ns(self) -> int:
        return self.simulator.time_ns

    @property
    def phase(self) -> SimPhase:
        if self.simulator.crashed:
            return SimPhase.CRASHED
        return SimPhase.RUNNING if self.steps else SimPhase.IDLE

    @property
    def command_age_s(self) -> float:
        """[s of sim time] since the last command took effect (the start counts as one)."""
        return (self.time_ns - self._command_ns) * 1e-9

    def advance(self, command=None) -> StepResult:
        """Simulate one control period with `command` [rad/s] (4).

        `command` None means no new one came for this period (counted in command_timeouts): the
        last one goes on while it is younger than command_timeout_s, then the failsafe levels
        the vehicle at hover thrust, then stops the motors (quad_sim.failsafe).
        """
        applied = self.applied_command(command)
        if self.wind is None:
            result = self.simulator.step(applied, self._period_s)
        else:
            result = self.simulator.step(applied, self._period_s, self.wind.advance())
        self.account(result)
        return result

    def applied_command(self, command=None):
        """The first half of `advance`: the command this period applies for `command` (None:
        none new), counted as `advance` counts it. A swarm's loop (quad_sim.swarm_loop) steps
        every vehicle at once between the halves."""
        if command is None:
            self.command_timeouts += 1
            stage = self.watchdog.stage(self.command_age_s)
            applied = self.watchdog.command(stage, self.simulator.rigid_body, self.held_command)
        else:
            self.held_command = applied = command
            self._command_ns = self.time_ns
            stage = FailsafeStage.OFF
        self._enter(stage)
        return applied

    def account(self, result: StepResult) -> None:
        """The second half of `advance`: count the period stepped, apply a pending reset, note
        what changed."""
        self.steps += 1
        if self._reset_pending:
            self._apply_reset()
        self._track(result)

    @property
    def wind_speed(self) -> tuple:
        """[m/s] the wind of the last period, world frame (calm: zeros)."""
        return self.wind.current if self.wind is not None else (0.0, 0.0, 0.0)

    def measured_rigid_body(self, true_body: list) -> list:
        """What /odom carries for the true state `true_body` (13 floats) of this period: call it
        once per published state (noise and latency advance with it)."""
        return true_body if self.sensor is None else self.sensor.measure(true_body)

    def apply_world_update(self, update) -> str:
        """Apply a world update to the crash check: '' when applied, else why not (the world
        stays as it was)."""
        if self.world is None:
            return 'this sim has no world (parameter world_file is empty)'
        try:
            world, _ = self.world.apply(update)
        except WorldUpdateError as error:
            return str(error)
        self.simulator.set_world(world)
        self._note(f'world update applied: {update.describe()}')
        return ''

    def _enter(self, stage: FailsafeStage) -> None:
        """Say when the failsafe takes over, stops the motors, or hands back to commands."""
        if stage is self.failsafe:
            return
        age = self.command_age_s
        if stage is FailsafeStage.LEVELLING:
            self.failsafe_activations += 1
            self._note(f'failsafe: no command for {age:.3f} s (command_timeout_s): levelling at '
                       f'hover thrust')
        elif stage is FailsafeStage.MOTORS_STOPPED:
            self._note(f'failsafe: no command for {age:.3f} s (motor_stop_timeout_s): motors '
                       f'stopped')
        else:
            self._note(f'commands again after {age:.3f} s: failsafe off')
        self.failsafe = stage

    def reject(self, reason: str) -> None:
        """Record a command that was not used (wrong stamp, not finite)."""
        self.ignored_commands += 1
        # Kept for the next status but not published by itself: a stray publisher could flood.
        self._message = f'ignored a command: {reason} ({self.ignored_commands} so far)'

    def request_reset(self) -> str:
        """Reset the vehicle to the initial state; returns what will happen, for the service."""
        if self.steps == 0:
            self._apply_reset()
            return 'vehicle reset to the initial state'
        self._reset_pending = True
        return f'vehicle reset to the initial state at the end of the period after ' \
               f't = {self.time_ns * 1e-9:.3f} s'

    def take_changed(self) -> bool:
        """True once after the phase, ground contact or message changed (publish a status)."""
        changed, self._changed = self._changed, False
        return changed

    def report(self, wall_elapsed_s: float) -> SimReport:
        factor = self.time_ns * 1e-9 / wall_elapsed_s if wall_elapsed_s > 0 else 0.0
        return SimReport(self.phase, self.mode, self.simulator.on_ground, self._message,
                         self.time_ns, self.steps, self.command_timeouts, factor,
                         self.failsafe, self.command_age_s, self.failsafe_activations)

    def note(self, message: str) -> None:
        """Set the status message (e.g. what the node is waiting for)."""
        self._note(message)

    def _note(self, message: str) -> None:
        if message != self._message:
            self._message = message
            self._changed = True

    def _apply_reset(self) -> None:
        self._reset_pending = False
        self.simulator.reset(self.initial_state, time=self.simulator.time)
        if self.sensor is not None:
            self.sensor.reset()
        self.held_command = tuple(float(v) for v in self.initial_state.rotor_speeds)
        self._command_ns = self.time_ns
        self.failsafe = FailsafeStage.OFF
        self._note(f'vehicle reset at t = {self.time_ns * 1e-9:.3f} s')

    def _track(self, result: StepResult) -> None:
        if result.crashed != self._last_crashed:
            self._last_crashed = result.crashed
            if result.crashed:
                self._note(result.message)
            self._changed = True
        if result.on_ground != self._last_on_ground:
            self._last_on_ground = result.on_ground
            self._changed = True
        if self.steps == 1:
            self._note('running')
            self._changed = True
