"""The vehicle: every physical constant of the simulated and controlled quadrotor, its named
presets and its description (pure: no ROS).

Presets are the YAML files of config/vehicles/, each value with its unit and source:
- 'meam620': the MEAM 620 flightsim Crazyflie 2.0 that the seed paper used (plus layout, no motor
  model, no drag): ideal, the default, so that the seed can be reproduced;
- 'crazyflie': the Crazyflie 2.x as rotorpy models it (system-identified: X layout, motor lag,
  rotor drag and induced inflow).
A vehicle is named by a preset or a YAML file of the same fields (`load_vehicle`), so the choice is
always explicit. Its description (`VehicleParams.description`, YAML of every field) is what the
simulator publishes on /vehicle_description and the other nodes compare with their own.

Frames: body frame FLU (REP-103), z up through the rotor disc; rotor i of `rotor_positions` is
entry i of quad_msgs/RotorSpeeds.
"""
from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np
import yaml

from quad_config.fields import (ConfigError, documented, from_mapping, require, require_choice,
                                require_non_negative, require_positive, required)
from quad_config.files import read_yaml
from quad_config.paths import VEHICLES, resolve

PLUS_LAYOUT = 'plus'
X_LAYOUT = 'x'
DEFAULT_VEHICLE = 'meam620'
"""The preset every node and tool uses unless told otherwise."""
AERODYNAMIC_FIELDS = ('rotor_drag_coefficient', 'induced_inflow_coefficient',
                      'frame_drag_coefficient_xy', 'frame_drag_coefficient_z')
"""The VehicleParams fields of the aerodynamic model (0 each: not modelled)."""
STANDARD_GRAVITY = 9.81
"""[m/s^2] the gravity of the seed's flightsim and of rotorpy's Multirotor."""


@dataclasses.dataclass(frozen=True)
class VehicleParams:
    """Rigid-body, rotor, motor and aerodynamic constants of a quadrotor, SI units. The model
    terms that a vehicle may lack (motor lag, rotor and frame drag) default to 0: not
    modelled. The aerodynamics are rotorpy's Multirotor model (rotor drag and induced inflow per
    rotor, quadratic parasitic drag; its translational lift and blade flapping are not
    modelled); quad_sim.dynamics applies them to the velocity relative to the air (wind)."""

    mass: float = required('[kg] total mass')
    inertia_xx: float = required('[kg m^2] principal inertia about body x')
    inertia_yy: float = required('[kg m^2] principal inertia about body y')
    inertia_zz: float = required('[kg m^2] principal inertia about body z')
    arm_length: float = required('[m] centre of mass to each rotor axis')
    thrust_coefficient: float = required('[N/(rad/s)^2] k_F: rotor thrust = k_F w^2')
    moment_coefficient: float = required(
        '[N m/(rad/s)^2] k_M: rotor reaction moment about z = k_M w^2')
    rotor_speed_min: float = required('[rad/s] lowest rotor speed')
    rotor_speed_max: float = required('[rad/s] highest rotor speed')
    rotor_layout: str = required(
        "'plus' (seed eq. (10): rotors on +x, +y, -x, -y) or 'x' (rotorpy: front-left, "
        "front-right, back-right, back-left)")
    gravity: float = documented(STANDARD_GRAVITY,
                                '[m/s^2] gravitational acceleration, along -z of map')
    motor_time_constant: float = documented(
        0.0, '[s] first-order motor lag of the rotor speeds; 0: none')
    rotor_drag_coefficient: float = documented(
        0.0, '[kg/rad] k_d: in-plane rotor drag (H force) of a rotor, -w k_d u_xy, for its '
             'speed w [rad/s] and its hub velocity u [m/s] relative to the air (body frame); '
             '0: none')
    induced_inflow_coefficient: float = documented(
        0.0, '[kg/rad] k_z: thrust lost to induced inflow, -w k_z u_z, along the rotor axis; '
             '0: none')
    frame_drag_coefficient_xy: float = documented(
        0.0, '[kg/m] c_D: parasitic drag of the frame along body x and y, -|u| c_D u_xy for '
             'the airspeed u of the centre of mass (body frame); 0: none')
    frame_drag_coefficient_z: float = documented(
        0.0, '[kg/m] c_D of the frame along body z, -|u| c_D u_z; 0: none')
    name: str = dataclasses.field(default='', compare=False, metadata={
        'doc': 'the preset or file the vehicle came from (not a constant: not compared)'})

    def __post_init__(self):
        require_positive(self, 'mass', 'inertia_xx', 'inertia_yy', 'inertia_zz', 'arm_length',
                         'thrust_coefficient', 'moment_coefficient', 'rotor_speed_max', 'gravity')
        require_non_negative(self, 'rotor_speed_min', 'motor_time_constant',
                             *AERODYNAMIC_FIELDS)
        require(self.rotor_speed_min < self.rotor_speed_max,
                'rotor_speed_min must be below rotor_speed_max')
        require_choice(self, 'rotor_layout', (PLUS_LAYOUT, X_LAYOUT))
        require(self.max_thrust > self.weight,
                f'the rotors cannot lift the vehicle: max thrust {self.max_thrust:.4g} N '
                f'<= weight {self.weight:.4g} N')

    @classmethod
    def from_yaml(cls, path, name: str = '') -> VehicleParams:
        """Parameters from a YAML mapping of field names (unknown, missing or mistyped fields
        rejected with a ConfigError naming the file and the field)."""
        mapping = read_yaml(path)
        mapping.setdefault('name', name or str(path))
        return from_mapping(cls, mapping, str(path))

    @property
    def description(self) -> str:
        """Every field as YAML (floats exactly, as repr): what /vehicle_description carries."""
        return yaml.safe_dump(dataclasses.asdict(self), sort_keys=False)

    @classmethod
    def from_description(cls, text: str, source: str = 'vehicle description') -> VehicleParams:
        """The vehicle of a `description`; ConfigError naming what is wrong."""
        try:
            mapping = yaml.safe_load(text)
        except yaml.YAMLError as error:
            raise ConfigError(f'{source}: not valid YAML: {error}') from None
        return from_mapping(cls, mapping, source)

    def differences(self, other: VehicleParams) -> list:
        """'field: this vs other' for every physical constant that differs ([] when none; the
        name is not compared)."""
        return [f'{f.name}: {getattr(self, f.name)!r} vs {getattr(other, f.name)!r}'
                for f in dataclasses.fields(self)
                if f.name != 'name' and getattr(self, f.name) != getattr(other, f.name)]

    @property
    def has_aerodynamics(self) -> bool:
        """Whether any rotor or frame drag coefficient is non-zero."""
        return any(getattr(self, name) > 0 for name in AERODYNAMIC_FIELDS)

    @property
    def inertia(self) -> np.ndarray:
        """[kg m^2] 3x3 inertia matrix in the body frame."""
        return np.diag([self.inertia_xx, self.inertia_yy, self.inertia_zz])

    @property
    def weight(self) -> float:
        """[N]"""
        return self.mass * self.gravity

    @property
    def max_thrust(self) -> float:
        """[N] collective thrust with every rotor at rotor_speed_max."""
        return 4.0 * self.thrust_coefficient * self.rotor_speed_max ** 2

    @property
    def hover_rotor_speed(self) -> float:
        """[rad/s] the speed of each rotor that balances gravity."""
        return math.sqrt(self.weight / (4.0 * self.thrust_coefficient))

    @functools.cached_property
    def rotor_positions(self) -> np.ndarray:
        """[m] 4x3 rotor hub positions in the body frame (FLU), row i is rotor i.

        plus: rotors on +x, +y, -x, -y (seed eq. (10)). x: rotorpy's Crazyflie numbering
        (rotorpy/vehicles/crazyflie_params.py, rotor_pos r1..r4): front-left, front-right,
        back-right, back-left. Entries are exact multiples of arm_length (no cos/sin round-off),
        so equal rotor speeds give exactly zero roll and pitch moments.
        """
        length = self.arm_length
        if self.rotor_layout == PLUS_LAYOUT:
            planar = ((length, 0.0), (0.0, length), (-length, 0.0), (0.0, -length))
        else:
            side = length / math.sqrt(2.0)
            planar = ((side, side), (side, -side), (-side, -side), (-side, side))
        return np.array([(x, y, 0.0) for x, y in planar])

    @functools.cached_property
    def rotor_directions(self) -> np.ndarray:
        """Sign of each rotor's reaction moment about body +z (+1: the rotor spins clockwise).

        A rotor spinning clockwise seen from above (angular velocity along -z) drags the air
        clockwise and so pushes the body counter-clockwise, i.e. +z. Both layouts alternate
        +1, -1, +1, -1 around the vehicle, so diagonal rotors turn the same way (seed eq. (10)
        for plus; rotorpy's rotor_directions for x).
        """
        return np.array([1.0, -1.0, 1.0, -1.0])

    @functools.cached_property
    def mixer(self) -> np.ndarray:
        """4x4 matrix M with [u1, tau_x, tau_y, tau_z] = M @ w^2 (N, N m; w in rad/s).

        Row 0 sums the thrusts; rows 1-2 are the moments r_i x (0, 0, k_F w_i^2); row 3 the rotor
        reaction moments. For the plus layout this is the seed's eq. (10).
        """
        positions = self.rotor_positions
        return np.vstack([
            np.full(4, self.thrust_coefficient),
            self.thrust_coefficient * positions[:, 1],   # (r x F e_z)_x = y F
            -self.thrust_coefficient * positions[:, 0],  # (r x F e_z)_y = -x F
            self.moment_coefficient * self.rotor_directions,
        ])

    @functools.cached_property
    def mixer_inverse(self) -> np.ndarray:
        """4x4 inverse of `mixer`: w^2 = mixer_inverse @ [u1, tau_x, tau_y, tau_z]."""
        return np.linalg.inv(self.mixer)


@functools.lru_cache(maxsize=32)
def _load(path: str, name: str) -> VehicleParams:
    return VehicleParams.from_yaml(path, name)


def load_vehicle(spec: str = DEFAULT_VEHICLE) -> VehicleParams:
    """The vehicle `spec` names: a preset ('meam620', 'crazyflie', ...: config/vehicles/) or a
    YAML file of VehicleParams fields. ConfigError starting 'vehicle:' and naming the file, the
    field or the unknown preset."""
    try:
        return _load(str(resolve(spec, VEHICLES)), str(spec))
    except ConfigError as error:
        raise ConfigError(f'vehicle: {error}') from None


def vehicle_field():
    """The `vehicle` option of every node and tool that needs one (the same text everywhere;
    quad-fly --vehicle sets it once for the whole graph)."""
    return documented(DEFAULT_VEHICLE, "vehicle preset (config/vehicles/: 'meam620', "
                      "'crazyflie') or YAML file of quad_model VehicleParams fields; nodes "
                      'started by hand compare theirs with /vehicle_description')
