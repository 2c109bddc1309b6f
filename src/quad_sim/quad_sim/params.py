"""Physical parameters of the simulated quadrotor: the one home of every vehicle constant.

Defaults are the MEAM 620 flightsim Crazyflie 2.0 values that the seed paper used
(flightsim/crazyflie_params.py: "k_thrust is inferred from 14.5 g thrust at 2500 rad/s, k_drag is
mostly made up"). Other sources disagree (rotorpy uses an X rotor layout and a ten times larger
k_M); alternatives are YAML files in config/vehicles/, loaded with `CrazyflieParams.from_yaml`, so
the choice is always explicit.

Frames: body frame FLU (REP-103), z up through the rotor disc; rotor i of `rotor_positions` is
entry i of quad_msgs/RotorSpeeds.
"""
from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np

from quad_common.config import (documented, from_mapping, read_yaml, require, require_choice,
                                require_non_negative, require_positive)

PLUS_LAYOUT = 'plus'
X_LAYOUT = 'x'


@dataclasses.dataclass(frozen=True)
class CrazyflieParams:
    """Rigid-body, rotor and motor constants of a quadrotor, SI units."""

    mass: float = documented(0.030, '[kg] total mass')
    inertia_xx: float = documented(1.43e-5, '[kg m^2] principal inertia about body x')
    inertia_yy: float = documented(1.43e-5, '[kg m^2] principal inertia about body y')
    inertia_zz: float = documented(2.89e-5, '[kg m^2] principal inertia about body z')
    arm_length: float = documented(0.046, '[m] centre of mass to each rotor axis')
    thrust_coefficient: float = documented(
        2.3e-08, '[N/(rad/s)^2] k_F: rotor thrust = k_F w^2')
    moment_coefficient: float = documented(
        7.8e-11, '[N m/(rad/s)^2] k_M: rotor reaction moment about z = k_M w^2')
    rotor_speed_min: float = documented(0.0, '[rad/s] lowest rotor speed')
    rotor_speed_max: float = documented(2500.0, '[rad/s] highest rotor speed')
    rotor_layout: str = documented(
        PLUS_LAYOUT,
        "'plus' (seed eq. (10): rotors on +x, +y, -x, -y) or 'x' (rotorpy: front-left, "
        "front-right, back-right, back-left)")
    gravity: float = documented(9.81, '[m/s^2] gravitational acceleration, along -z of map')
    motor_time_constant: float = documented(
        0.0, '[s] first-order motor lag of the rotor speeds; 0 turns the lag off')
    drag_coefficient_xy: float = documented(
        0.0, '[N/(m/s)] linear drag along body x and y; 0 turns drag off')
    drag_coefficient_z: float = documented(0.0, '[N/(m/s)] linear drag along body z; 0: off')

    def __post_init__(self):
        require_positive(self, 'mass', 'inertia_xx', 'inertia_yy', 'inertia_zz', 'arm_length',
                         'thrust_coefficient', 'moment_coefficient', 'rotor_speed_max', 'gravity')
        require_non_negative(self, 'rotor_speed_min', 'motor_time_constant',
                             'drag_coefficient_xy', 'drag_coefficient_z')
        require(self.rotor_speed_min < self.rotor_speed_max,
                'rotor_speed_min must be below rotor_speed_max')
        require_choice(self, 'rotor_layout', (PLUS_LAYOUT, X_LAYOUT))
        require(self.max_thrust > self.weight,
                f'the rotors cannot lift the vehicle: max thrust {self.max_thrust:.4g} N '
                f'<= weight {self.weight:.4g} N')

    @classmethod
    def from_yaml(cls, path) -> CrazyflieParams:
        """Parameters from a YAML mapping of field names (unknown or mistyped fields rejected)."""
        return from_mapping(cls, read_yaml(path), str(path))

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
