"""Rotor allocation: collective thrust and body moments to the four rotor speeds.

The inverse of the seed's mixer, eq. (10) (quad_sim VehicleParams.mixer_inverse), gives the
squared rotor speeds, w^2 = M^-1 [u1, tau_x, tau_y, tau_z]. When that asks for speeds outside
[rotor_speed_min, rotor_speed_max], authority is given up in order of importance for staying
upright and in the air, yaw (the weakest axis and the least urgent) always last:

1. the collective thrust is clipped to what the rotors can produce;
2. the roll/pitch moment is kept whole if the spread of the rotor speeds allows it, by moving the
   collective thrust as little as needed (up from a near-zero demand: without it a vehicle that
   asks for no thrust has no roll/pitch authority and cannot right itself; down from a
   near-maximum one); if even the full spread is too small, the moment is scaled down (its
   direction kept) to fill it;
3. the yaw moment is scaled down to what still fits on top.

Each step is closed form because w^2 is affine in the collective shift and in the scales.
"""
from __future__ import annotations

import math
import typing

from quad_model.vehicle import VehicleParams


class MixerResult(typing.NamedTuple):
    rotor_speeds: tuple[float, float, float, float]  # [rad/s], rotor order of VehicleParams
    saturated: bool  # the demand was outside the rotor limits and was changed


def _max_scale(base, step, low: float, high: float) -> float:
    """Largest s in [0, 1] with low <= base_i + s * step_i <= high for all i (base in range)."""
    s = 1.0
    for b, d in zip(base, step):
        if d > 0.0 and b + d > high:
            s = min(s, (high - b) / d)
        elif d < 0.0 and b + d < low:
            s = min(s, (low - b) / d)
    return max(s, 0.0)


class RotorMixer:
    """Allocation of (u1 [N], tau [N m]) to rotor speeds [rad/s] for one vehicle."""

    def __init__(self, params: VehicleParams):
        inverse = params.mixer_inverse.tolist()
        thrust_column = [row[0] for row in inverse]
        if max(thrust_column) - min(thrust_column) > 1e-9 * max(map(abs, thrust_column)):
            raise ValueError('RotorMixer needs a layout where collective thrust loads every '
                             'rotor equally (the plus and x layouts do)')
        # w^2 of each rotor per newton of collective thrust.
        self._speed_squared_per_newton = thrust_column[0]
        self._roll_pitch_columns = [(row[1], row[2]) for row in inverse]
        self._yaw_column = [row[3] for row in inverse]
        self._low = params.rotor_speed_min ** 2
        self._high = params.rotor_speed_max ** 2
        self.min_thrust = self._low / self._speed_squared_per_newton
        self.max_thrust = self._high / self._speed_squared_per_newton

    def allocation(self) -> tuple:
        """The constants of `mix`, for its compiled copy (quad_control.kernels): w^2 per newton
        of collective thrust, the (roll, pitch) w^2 per N m of each rotor, the yaw w^2 per N m of
        each rotor, and the squared speed limits [rad^2/s^2] (low, high)."""
        return (self._speed_squared_per_newton, tuple(self._roll_pitch_columns),
                tuple(self._yaw_column), self._low, self._high)

    def mix(self, thrust: float, moments) -> MixerResult:
        """Rotor speeds for the collective thrust [N] and body moments (3,) [N m]."""
        low, high = self._low, self._high
        clipped = min(max(thrust, self.min_thrust), self.max_thrust)
        collective = clipped * self._speed_squared_per_newton
        tau_x, tau_y, tau_z = moments
        roll_pitch = [cx * tau_x + cy * tau_y for cx, cy in self._roll_pitch_columns]
        spread = max(roll_pitch) - min(roll_pitch)
        roll_pitch_scale = 1.0
        if spread > high - low:
            roll_pitch_scale = (high - low) / spread
            roll_pitch = [roll_pitch_scale * d for d in roll_pitch]
        # Smallest collective shift that brings every rotor into [low, high] (one exists now
        # that the spread fits).
        lowest, highest = collective + min(roll_pitch), collective + max(roll_pitch)
        shift = low - lowest if lowest < low else (high - highest if highest > high else 0.0)
        base = [collective + shift + d for d in roll_pitch]
        yaw = [c * tau_z for c in self._yaw_column]
        yaw_scale = _max_scale(base, yaw, low, high)
        # The final clip only removes rounding below/above the limits.
        speeds = tuple(math.sqrt(min(max(b + yaw_scale * d, low), high))
                       for b, d in zip(base, yaw))
        saturated = (clipped != thrust or roll_pitch_scale < 1.0 or shift != 0.0
                     or yaw_scale < 1.0)
        return MixerResult(speeds, saturated)
