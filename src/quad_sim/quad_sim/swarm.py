"""One simulator for every vehicle of a swarm: one compiled call per control period (no rclpy).

`SwarmSimulator` holds the vehicles' rigid bodies and rotor speeds in stacked arrays, (n, 13) and
(n, 4), and one QuadrotorSimulator per vehicle whose state lives in its row of them (`storage`):
each keeps its own VehicleParams, clock, floor contact and crash, and validates and reports as a
lone vehicle does. `step` clips every command to its vehicle's limits and runs
quad_sim.dynamics.advance for every flying vehicle, each with its own model and wind, in one
compiled call (`advance_swarm`), so a period costs one Python-to-numba transition however many
vehicles fly; then the vehicles are tested against each other.

Vehicle-vehicle collisions: two vehicles collide when one's centre enters the other's separation
ellipsoid (quad_model.separation: normalised distance < 1), tested after each control period
(a Crazyflie at 2 m/s moves 4 mm in a 500 Hz period, 3 % of the 0.12 m radius) on every pair of
which one is still flying, in one compiled pass. Both vehicles crash, each message naming the
other; a crashed vehicle stays frozen where it crashed (an obstacle to the others).
World collisions are each vehicle's, as for one vehicle.
"""
from __future__ import annotations

import typing

import numba
import numpy as np

from quad_model.separation import SeparationModel
from quad_model.state import VehicleState
from quad_model.vehicle import VehicleParams
from quad_sim import dynamics
from quad_sim.simulator import QuadrotorSimulator, SimulatorConfig, SimulatorError

# Columns of the per-vehicle outcome of `advance_swarm`.
_DONE, _CONTACT, _BLOCK, _ON_GROUND, _CLIPPED = range(5)
OUTCOME_SIZE = 5


@numba.njit(cache=True)
def advance_swarm(bodies, rotors, commands, models, options, limits, bounds, blocks, count, h,
                  winds, flying, outcome):
    """dynamics.advance for every vehicle i with flying[i]: `count` sub-steps of `h` [s] of
    bodies[i] (n, 13) and rotors[i] (n, 4) in place, holding commands[i] [rad/s] clipped to
    limits[i] (low, high) and winds[i] [m/s]; models[i] and options[i] its vehicle's. Writes
    outcome[i] = (sub-steps done, contact code, block, on ground, clipped)."""
    for i in range(bodies.shape[0]):
        if not flying[i]:
            continue
        low, high = limits[i, 0], limits[i, 1]
        clipped = 0
        c = np.empty(4)
        for k in range(4):
            value = commands[i, k]
            if value < low or value > high:
                clipped = 1
                value = min(max(value, low), high)
            c[k] = value
        done, contact, block, on_ground = dynamics.advance(
            bodies[i], rotors[i], (c[0], c[1], c[2], c[3]), models[i], options[i], bounds,
            blocks, count, h, winds[i])
        outcome[i, _DONE] = done
        outcome[i, _CONTACT] = contact
        outcome[i, _BLOCK] = block
        outcome[i, _ON_GROUND] = on_ground
        outcome[i, _CLIPPED] = clipped


@numba.njit(cache=True)
def separation_conflicts(bodies, inverse_radii, flying, pairs, distances):
    """The pairs (i, j), i < j, of which one is flying whose centres are closer than the
    separation (|diag(1/r) (p_j - p_i)| < 1), into `pairs` (n (n - 1) / 2, 2) and their
    normalised distances into `distances`; returns how many."""
    found = 0
    n = bodies.shape[0]
    rx, ry, rz = inverse_radii[0], inverse_radii[1], inverse_radii[2]
    for i in range(n):
        for j in range(i + 1, n):
            if not (flying[i] or flying[j]):
                continue
            dx = (bodies[j, 0] - bodies[i, 0]) * rx
            dy = (bodies[j, 1] - bodies[i, 1]) * ry
            dz = (bodies[j, 2] - bodies[i, 2]) * rz
            squared = dx * dx + dy * dy + dz * dz
            if squared < 1.0:
                pairs[found, 0], pairs[found, 1] = i, j
                distances[found] = np.sqrt(squared)
                found += 1
    return found


class SwarmVehicle(typing.NamedTuple):
    """One vehicle of a SwarmSimulator: its namespace, constants and start."""

    name: typing.Optional[str]   # ROS namespace ('cf1'); None for a one-vehicle world
    params: VehicleParams
    initial_state: VehicleState


class SwarmSimulator:
    """Fixed-step RK4 simulator of n quadrotors in one world, stepped by one compiled call."""

    def __init__(self, vehicles: typing.Sequence[SwarmVehicle],
                 config: SimulatorConfig = SimulatorConfig(), world=None,
                 separation: SeparationModel = SeparationModel()):
        if not vehicles:
            raise SimulatorError('a swarm needs one vehicle or more')
        count = len(vehicles)
        self.names = tuple(vehicle.name for vehicle in vehicles)
        self.separation = separation
        self.bodies = np.zeros((count, dynamics.RIGID_BODY_SIZE))
        self.rotors = np.zeros((count, 4))
        self.simulators = []
        for index, vehicle in enumerate(vehicles):
            try:
                self.simulators.append(QuadrotorSimulator(
                    vehicle.params, config, world, vehicle.initial_state,
                    storage=(self.bodies[index], self.rotors[index])))
            except SimulatorError as error:
                raise SimulatorError(f'{self.label(index)}: {error}') from None
        models = [simulator.model for simulator in self.simulators]
        self._models = np.array([model for model, _, _ in models])
        self._options = np.array([options for _, options, _ in models], dtype=np.int64)
        self._limits = np.array([limits for _, _, limits in models])
        self._inverse_radii = 1.0 / separation.radii
        self._flying = np.ones(count, dtype=np.bool_)
        self._outcome = np.zeros((count, OUTCOME_SIZE), dtype=np.int64)
        self._calm = np.zeros((count, 3))
        self._pairs = np.zeros((max(1, count * (count - 1) // 2), 2), dtype=np.int64)
        self._distances = np.zeros(len(self._pairs))
        self._check_starts()

    def __len__(self) -> int:
        return len(self.simulators)

    def label(self, index: int) -> str:
        """How messages name vehicle `index`: its name, else 'vehicle <index>'."""
        name = self.names[index]
        return name if name is not None else f'vehicle {index}'

    @property
    def time_ns(self) -> int:
        """[ns] simulation time (every vehicle's clock is the same)."""
        return self.simulators[0].time_ns

    @property
    def positions(self) -> np.ndarray:
        """(n, 3) [m] every vehicle's position (a copy)."""
        return self.bodies[:, 0:3].copy()

    def set_world(self, world) -> None:
        """Every vehicle tests contacts against `world` from now on (QuadrotorSimulator's)."""
        for simulator in self.simulators:
            simulator.set_world(world)

    def step(self, commands, duration: float, winds=None) -> list:
        """Hold commands[i] [rad/s] (n, 4) and winds[i] [m/s] (n, 3, world frame; None: calm)
        for `duration` [s] on every vehicle: one StepResult per vehicle, as
        QuadrotorSimulator.step gives (commands clipped, crashes frozen), and vehicles that came
        within the separation crashed, naming each other. SimulatorError naming the vehicle for
        a command or wind that is not finite, or a bad duration; nothing is stepped then."""
        commands = self._checked(commands, 4, 'rotor speed command')
        winds = self._calm if winds is None else self._checked(winds, 3, 'wind')
        if not (np.isfinite(duration) and duration > 0.0):
            raise SimulatorError(f'step duration must be a finite number > 0, got {duration!r}')
        for index, simulator in enumerate(self.simulators):
            self._flying[index] = not simulator.crashed
        self._outcome[:] = 0
        first = self.simulators[0]
        count, h = first.substeps(duration)
        advance_swarm(self.bodies, self.rotors, commands, self._models, self._options,
                      self._limits, first.geometry.bounds, first.geometry.blocks, count, h,
                      winds, self._flying, self._outcome)
        outcome = self._outcome.tolist()
        results = [simulator.account_step(duration, bool(row[_CLIPPED]), row[_CONTACT],
                                          row[_BLOCK], bool(row[_ON_GROUND]), row[_DONE])
                   for simulator, row in zip(self.simulators, outcome)]
        if len(self.simulators) > 1:
            self._collide(results)
        return results

    def _checked(self, values, width: int, what: str) -> np.ndarray:
        array = np.asarray(values, dtype=np.float64)
        if array.shape != (len(self), width):
            raise SimulatorError(f'{what}s must be ({len(self)}, {width}), got {array.shape}')
        if not np.isfinite(array).all():
            index = int(np.flatnonzero(~np.isfinite(array).all(axis=1))[0])
            raise SimulatorError(f'{self.label(index)}: {what} must be finite, got '
                                 f'{array[index].tolist()}')
        return array

    def _collide(self, results: list) -> None:
        """Both vehicles of every pair within the separation crash, naming each other."""
        for index, simulator in enumerate(self.simulators):
            self._flying[index] = not simulator.crashed
        found = separation_conflicts(self.bodies, self._inverse_radii, self._flying,
                                     self._pairs, self._distances)
        time = self.time_ns * 1e-9
        for (i, j), distance in zip(self._pairs[:found].tolist(),
                                    self._distances[:found].tolist()):
            results[i] = self.simulators[i].collide(self.label(j), distance, time)
            results[j] = self.simulators[j].collide(self.label(i), distance, time)

    def _check_starts(self) -> None:
        if len(self) < 2:
            return
        i, j, distance = self.separation.closest_pair(self.positions)
        if distance < 1.0:
            raise SimulatorError(f'{self.label(j)} starts {distance:.3g} of the separation from '
                                 f'{self.label(i)} (normalised distance < 1)')
