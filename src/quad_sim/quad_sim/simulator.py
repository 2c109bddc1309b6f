"""The quadrotor simulator core: rotor-speed commands in, rigid-body motion out (pure, no rclpy).

`QuadrotorSimulator.step(command, duration)` holds the command (zero-order hold) for `duration`
seconds, split into fixed RK4 sub-steps at `SimulatorConfig.physics_rate_hz`. Commands are
clipped to the rotor speed limits; with motor lag the actual rotor speeds follow the command as a
first-order system (solved exactly over each sub-step, so the lag is stable for any time
constant). After every sub-step the vehicle is tested against the world: the floor (the world's
z minimum) stops a descent and the vehicle rests there; entering a block, or leaving the bounds
other than through the floor, is a crash, after which the vehicle stays frozen until `reset`.
The same inputs give bit-identical outputs (no randomness, no adaptive steps). The arithmetic is
in the compiled kernels of quad_sim.dynamics; this class validates inputs and keeps the state.
"""
from __future__ import annotations

import dataclasses
import math
import typing

import numpy as np

from quad_config.fields import documented, require_positive
from quad_model.state import VehicleState
from quad_model.vehicle import VehicleParams
from quad_sim import dynamics
from quad_sim.contact import Contact, WorldGeometry


_CALM = (0.0, 0.0, 0.0)


class SimulatorError(ValueError):
    """An input the simulator cannot use: a bad command, duration or initial state."""


@dataclasses.dataclass(frozen=True)
class SimulatorConfig:
    """Integration and model options of the simulator (the vehicle constants are in the params)."""

    physics_rate_hz: float = documented(
        1000.0, '[Hz] rate of the fixed RK4 sub-steps (the seed: 1 kHz)')
    motor_lag: bool = documented(
        True, "model the vehicle's first-order motor lag (its motor_time_constant; a vehicle "
              'without one has none); off: the rotors reach the command at once')
    drag: bool = documented(
        True, "model the vehicle's aerodynamics: rotor drag and induced inflow per rotor and "
              'the parasitic frame drag, from the velocity relative to the air (its '
              'rotor_drag_coefficient, induced_inflow_coefficient, frame_drag_coefficient_xy/z; '
              'a vehicle without them has none); off: no drag, and the wind has no effect')
    ground: bool = documented(
        True, 'the floor stops a descent (the world z minimum, z = 0 without a world); off: the '
              'vehicle falls through, which is out of bounds when there is a world')

    def __post_init__(self):
        require_positive(self, 'physics_rate_hz')

    def options(self, params: VehicleParams) -> int:
        """The dynamics option bits of this configuration for a vehicle: an effect is modelled
        when it is on here and the vehicle has it."""
        return ((dynamics.LAG if self.motor_lag and params.motor_time_constant > 0 else 0)
                | (dynamics.DRAG if self.drag and params.has_aerodynamics else 0)
                | (dynamics.GROUND if self.ground else 0))


class StepResult(typing.NamedTuple):
    """Outcome of one `QuadrotorSimulator.step` (a named tuple: one is built per control step,
    and a frozen dataclass costs ~2 us more to build)."""

    time: float                    # [s] simulation time after the step
    crashed: bool                  # the vehicle is (now or already) crashed and frozen
    on_ground: bool                # resting on the floor after the step
    clipped: bool                  # the command was outside the rotor speed limits
    contact: Contact = Contact.FREE  # why it crashed (OBSTACLE, OUT_OF_BOUNDS) or FREE
    block_index: int | None = None   # the block entered, for OBSTACLE
    message: str = ''                # human-readable crash description ('' when not crashed)


class QuadrotorSimulator:
    """Fixed-step RK4 simulator of one quadrotor, optionally in a world with floor and blocks."""

    def __init__(self, params: VehicleParams, config: SimulatorConfig = SimulatorConfig(),
                 world=None, initial_state: VehicleState | None = None, storage=None):
        """`storage` (None: its own): arrays (13,) and (4,) to hold the rigid body and the
        rotor speeds in place, rows of a swarm's stacked arrays (quad_sim.swarm) that one
        compiled call steps for every vehicle."""
        self.params = params
        self.config = config
        self.geometry = WorldGeometry.from_world(world) if world is not None else WorldGeometry()
        self._model = dynamics.model_vector(params, self.geometry.floor)
        self._options = self.geometry.options | config.options(params)
        self._substep = 1.0 / config.physics_rate_hz
        self._limits = (float(params.rotor_speed_min), float(params.rotor_speed_max))
        # Preallocated flat state: the rigid body (dynamics layout) and the actual rotor speeds.
        if storage is None:
            self._body = np.zeros(dynamics.RIGID_BODY_SIZE)
            self._rotors = np.zeros(4)
        else:
            self._body, self._rotors = storage
        self._wind = np.zeros(3)  # [m/s] the wind of the current step (held over it)
        self._time_ns = 0
        self._on_ground = False
        self._crash = None
        self.reset(initial_state if initial_state is not None else VehicleState())

    def set_world(self, world) -> None:
        """Test contacts against `world` from now on: the same bounds and floor (a world update
        adds and removes blocks only), other blocks. ValueError for other bounds."""
        geometry = WorldGeometry.from_world(world)
        if not (self.geometry.bounded and np.array_equal(geometry.bounds, self.geometry.bounds)):
            raise ValueError('a world update keeps the world bounds; the sim was built for '
                             f'{self.geometry.bounds.tolist()}, got {geometry.bounds.tolist()}')
        self.geometry = geometry

    # -- state ------------------------------------------------------------------------------

    @property
    def state(self) -> VehicleState:
        """A copy of the current state (views of one copy of the rigid body: the state is valid
        by construction, so it skips VehicleState's checks, which cost more than a physics
        step)."""
        body = self._body.copy()
        return VehicleState.of_arrays(body[0:3], body[3:6], body[6:10], body[10:13],
                                      self._rotors.copy())

    @property
    def rigid_body(self) -> list:
        """The state as 13 floats: position, velocity (world), quaternion x y z w, body rates.

        The allocation-light accessor for the node's per-step odometry (a new list).
        """
        return self._body.tolist()

    @property
    def models_motor_lag(self) -> bool:
        """Whether the rotor speeds lag the command (the option is on, the vehicle has a lag)."""
        return bool(self._options & dynamics.LAG)

    @property
    def rotor_speeds(self) -> tuple:
        """[rad/s] the 4 actual rotor speeds."""
        return tuple(self._rotors.tolist())

    @property
    def time(self) -> float:
        """[s] simulation time."""
        return self._time_ns * 1e-9

    @property
    def time_ns(self) -> int:
        """[ns] simulation time, kept as an integer so that it never drifts."""
        return self._time_ns

    @property
    def crashed(self) -> bool:
        return self._crash is not None

    @property
    def crash(self) -> StepResult | None:
        """The step that crashed (time, contact, block index, message), None while flying."""
        return self._crash

    @property
    def on_ground(self) -> bool:
        return self._on_ground

    def reset(self, state: VehicleState, time: float = 0.0) -> None:
        """Put the vehicle in `state` at `time` [s], clearing a crash.

        SimulatorError if the state is inside a block, outside the bounds, below the floor, or
        has rotor speeds outside the limits.
        """
        if not math.isfinite(time) or time < 0:
            raise SimulatorError(f'reset time must be a finite number >= 0, got {time!r}')
        low, high = self._limits
        if np.any(state.rotor_speeds < low) or np.any(state.rotor_speeds > high):
            raise SimulatorError(f'initial rotor speeds {state.rotor_speeds} are outside the '
                                 f'limits [{low}, {high}] rad/s')
        x, y, z = (float(v) for v in state.position)
        floor = self.geometry.floor
        if self.config.ground and z < floor:
            raise SimulatorError(f'initial position ({x:.3f}, {y:.3f}, {z:.3f}) is below the '
                                 f'floor z = {floor:.3f} m')
        contact, block = self.geometry.classify(x, y, z)
        if contact is not Contact.FREE:
            raise SimulatorError(f'initial position ({x:.3f}, {y:.3f}, {z:.3f}) is '
                                 f'{_contact_text(contact, block)}')
        self._body[:] = np.concatenate(
            [state.position, state.velocity, state.orientation, state.angular_velocity])
        self._rotors[:] = state.rotor_speeds
        self._time_ns = round(time * 1e9)
        self._crash = None
        self._on_ground = self.config.ground and z <= floor
        if self._on_ground:
            dynamics.rest_on_floor(self._body, floor)

    # -- stepping ---------------------------------------------------------------------------

    def step(self, rotor_speed_command, duration: float, wind=_CALM) -> StepResult:
        """Hold `rotor_speed_command` [rad/s] (4 values) and the `wind` [m/s] (3 values, world
        frame: the air's velocity, felt through the aerodynamics) for `duration` [s] and
        integrate.

        The command is clipped to the rotor speed limits (StepResult.clipped says so); a command
        that is not 4 finite numbers, or a negative/non-finite duration, raises SimulatorError
        and leaves the state unchanged. A crashed vehicle stays frozen; time still advances.
        The clock counts whole nanoseconds (`time_ns`): a duration is integrated exactly but
        added to the clock rounded to 1 ns.
        """
        command, clipped = self._clip_command(rotor_speed_command)
        if not (math.isfinite(duration) and duration >= 0.0):
            raise SimulatorError(f'step duration must be a finite number >= 0, got {duration!r}')
        start = self.time
        if self._crash is None and duration > 0.0:
            count = max(1, math.ceil(duration / self._substep - 1e-9))
            h = duration / count
            geometry = self.geometry
            done, contact, block, self._on_ground = dynamics.advance(
                self._body, self._rotors, command, self._model, self._options,
                geometry.bounds, geometry.blocks, count, h, _fill_wind(self._wind, wind))
            if contact != dynamics.FREE:
                self._freeze(Contact(contact), int(block), start + done * h)
        self._time_ns += round(duration * 1e9)
        if self._crash is not None:
            return self._crash._replace(time=self.time, clipped=clipped)
        return StepResult(self.time, False, self._on_ground, clipped)

    def compiled_step_arguments(self, duration: float) -> tuple:
        """For a compiled loop that steps this simulator itself (quad_harness.compiled_loop):
        what `step(command, duration)` passes to dynamics.advance besides the clipped command
        and the wind, (body, rotors, model, options, bounds, blocks, sub-steps, h), and the
        rotor speed limits (low, high) [rad/s] to clip the command to. The arrays are this
        simulator's own state, written in place; `account_steps` then brings the rest of it
        (clock, floor, crash) up to date. SimulatorError for a bad duration or a crashed
        vehicle (which `step` would hold frozen)."""
        if not (math.isfinite(duration) and duration > 0.0):
            raise SimulatorError(f'step duration must be a finite number > 0, got {duration!r}')
        if self._crash is not None:
            raise SimulatorError('the vehicle has crashed: only `step` holds it frozen')
        count = max(1, math.ceil(duration / self._substep - 1e-9))
        geometry = self.geometry
        return ((self._body, self._rotors, self._model, self._options, geometry.bounds,
                 geometry.blocks, count, duration / count), self._limits)

    def account_steps(self, steps: int, duration: float, contact: int, block: int,
                      on_ground: bool, substeps_done: int) -> None:
        """After a compiled loop ran `steps` periods of `duration` [s] on the arrays of
        `compiled_step_arguments`: the clock as `step` keeps it, the floor contact, and the
        crash of the last period (dynamics' contact code, its block, the sub-steps it did)."""
        period_ns = round(duration * 1e9)
        start = (self._time_ns + (steps - 1) * period_ns) * 1e-9
        self._time_ns += steps * period_ns
        self._on_ground = bool(on_ground)
        if contact != dynamics.FREE:
            count = max(1, math.ceil(duration / self._substep - 1e-9))
            self._freeze(Contact(contact), int(block), start + substeps_done * duration / count)

    def substeps(self, duration: float) -> tuple:
        """(sub-steps, their length h [s]) that `step` splits `duration` [s] > 0 into."""
        count = max(1, math.ceil(duration / self._substep - 1e-9))
        return count, duration / count

    @property
    def model(self) -> tuple:
        """(model vector, option bits, (low, high) rotor speed limits [rad/s]): what a compiled
        step of this vehicle passes to dynamics.advance (quad_sim.swarm stacks them)."""
        return self._model, self._options, self._limits

    def account_step(self, duration: float, clipped: bool, contact: int, block: int,
                     on_ground: bool, substeps_done: int) -> StepResult:
        """After a compiled call stepped this vehicle's storage one period of `duration` [s]
        (or held it, crashed): what `step` would have returned, its clock and crash kept the
        same way."""
        start = self.time
        if self._crash is None:
            self._on_ground = bool(on_ground)
            if contact != dynamics.FREE:
                _, h = self.substeps(duration)
                self._freeze(Contact(contact), int(block), start + substeps_done * h)
        self._time_ns += round(duration * 1e9)
        if self._crash is not None:
            return self._crash._replace(time=self.time, clipped=clipped)
        return StepResult(self.time, False, self._on_ground, clipped)

    def collide(self, other: str, normalised_distance: float, time: float) -> StepResult:
        """Crash into another vehicle named `other` at `time` [s]: frozen as after any crash
        (a vehicle already crashed keeps its first crash). The crash, as a StepResult."""
        if self._crash is None:
            for i in (3, 4, 5, 10, 11, 12):
                self._body[i] = 0.0
            self._freeze(Contact.VEHICLE, -1, time,
                         f'collided with {other} (normalised distance '
                         f'{normalised_distance:.3g} < 1 of the separation)')
        return self._crash._replace(time=self.time)

    def state_derivative(self, rotor_speed_command, wind=_CALM) -> np.ndarray:
        """The equations of motion at the current state: d/dt of position, velocity,
        quaternion x y z w, body rates (13) and the 4 rotor speeds, under the command (clipped
        as in `step`) and the wind [m/s, world frame]. What `step` integrates."""
        command, _ = self._clip_command(rotor_speed_command)
        wind = _fill_wind(np.zeros(3), wind)
        return dynamics.state_derivative(self._body, self._rotors, np.array(command),
                                         self._model, self._options, wind)

    def _clip_command(self, command):
        """(4-tuple of floats within the limits, whether any was clipped); SimulatorError."""
        try:
            c0, c1, c2, c3 = command
            values = (float(c0), float(c1), float(c2), float(c3))
            c0, c1, c2, c3 = values
        except (TypeError, ValueError):
            raise SimulatorError(
                f'rotor speed command must be 4 numbers, got {command!r}') from None
        low, high = self._limits
        if low <= c0 <= high and low <= c1 <= high and low <= c2 <= high and low <= c3 <= high:
            return values, False  # the per-step case: within the (finite) limits, so finite
        if not (math.isfinite(c0) and math.isfinite(c1) and math.isfinite(c2)
                and math.isfinite(c3)):
            raise SimulatorError(f'rotor speed command must be finite, got {values}')
        return tuple(min(max(v, low), high) for v in values), True

    def _freeze(self, contact: Contact, block: int, time: float, text: str = '') -> None:
        block = block if contact is Contact.OBSTACLE else None
        x, y, z = self._body[0:3].tolist()
        message = (f'crashed at ({x:.3f}, {y:.3f}, {z:.3f}) m: '
                   f'{text or _contact_text(contact, block)}')
        self._crash = StepResult(time, True, self._on_ground, False, contact, block, message)


def _fill_wind(out: np.ndarray, wind) -> np.ndarray:
    """`out` (3,) holding the wind as 3 finite floats [m/s]; SimulatorError otherwise."""
    try:
        wx, wy, wz = wind
        wx, wy, wz = float(wx), float(wy), float(wz)
    except (TypeError, ValueError):
        raise SimulatorError(f'wind must be 3 numbers [m/s], got {wind!r}') from None
    if not (math.isfinite(wx) and math.isfinite(wy) and math.isfinite(wz)):
        raise SimulatorError(f'wind must be finite, got {(wx, wy, wz)}')
    out[0], out[1], out[2] = wx, wy, wz
    return out


def _contact_text(contact: Contact, block) -> str:
    if contact is Contact.OBSTACLE:
        return f'inside obstacle block {block}'
    return 'outside the world bounds'
