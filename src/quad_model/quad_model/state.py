"""The vehicle state exchanged by the simulator core, the controller core and the conversions."""
from __future__ import annotations

import dataclasses

import numpy as np


@dataclasses.dataclass
class VehicleState:
    """Full state of the quadrotor at one instant.

    position          [m] (3,) centre of mass in the world frame `map` (ENU)
    velocity          [m/s] (3,) in the world frame
    orientation       (4,) unit quaternion x, y, z, w (ROS order), body (FLU) to world
    angular_velocity  [rad/s] (3,) body rates in the body frame
    rotor_speeds      [rad/s] (4,) actual rotor speeds, rotor order of VehicleParams
    """

    position: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(3))
    velocity: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(3))
    orientation: np.ndarray = dataclasses.field(
        default_factory=lambda: np.array([0.0, 0.0, 0.0, 1.0]))
    angular_velocity: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(3))
    rotor_speeds: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(4))

    def __post_init__(self):
        for name, size in (('position', 3), ('velocity', 3), ('orientation', 4),
                           ('angular_velocity', 3), ('rotor_speeds', 4)):
            value = np.array(getattr(self, name), dtype=np.float64).reshape(-1)
            if value.size != size:
                raise ValueError(f'VehicleState.{name} must have {size} entries, got {value.size}')
            if not np.all(np.isfinite(value)):
                raise ValueError(f'VehicleState.{name} must be finite, got {value}')
            setattr(self, name, value)
        norm = np.linalg.norm(self.orientation)
        if not 0.5 < norm < 1.5:
            raise ValueError(f'VehicleState.orientation must be a unit quaternion, norm {norm}')
        self.orientation = self.orientation / norm

    @classmethod
    def of_arrays(cls, position: np.ndarray, velocity: np.ndarray, orientation: np.ndarray,
                  angular_velocity: np.ndarray, rotor_speeds: np.ndarray) -> VehicleState:
        """A state holding these float64 arrays themselves, unchecked and uncopied: for arrays
        known to be valid and owned by the new state (a simulator's copy of its own state).
        The checked constructor costs ~10 times as much (five conversions, the checks and the
        quaternion's renormalisation)."""
        self = object.__new__(cls)
        self.position, self.velocity, self.orientation = position, velocity, orientation
        self.angular_velocity, self.rotor_speeds = angular_velocity, rotor_speeds
        return self

    def copy(self) -> VehicleState:
        return VehicleState(self.position.copy(), self.velocity.copy(), self.orientation.copy(),
                            self.angular_velocity.copy(), self.rotor_speeds.copy())
