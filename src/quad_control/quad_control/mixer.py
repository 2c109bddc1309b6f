"""Rotor allocation: collective thrust and body moments to the four rotor speeds.

The inverse of the seed's mixer, eq. (10) (quad_sim CrazyflieParams.mixer_inverse), gives the
squared rotor speeds, w^2 = M^-1 [u1, tau_x, tau_y, tau_z]. When that asks for speeds outside
[rotor_speed_min, rotor_speed_max], authority is given up in order of importance for staying in
the air and upright:

1. the collective thrust is clipped to what the rotors can produce at all;
2. the roll/pitch moment is scaled down (direction kept) until it fits on top of the thrust;
3. the yaw moment, the least important and weakest axis, is scaled down to what still fits.

Each scale is the largest s in [0, 1] keeping every rotor in range, found in closed form because
w^2 is affine in s.
"""
from __future__ import annotations

import math
import typing

from quad_sim.params import CrazyflieParams


class MixerResult(typing.NamedTuple):
    rotor_speeds: tuple[float, float, float, float]  # [rad/s], rotor order of CrazyflieParams
    saturated: bool  # the demand was outside the rotor limits and was reduced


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

    def __init__(self, params: CrazyflieParams):
        inverse = params.mixer_inverse.tolist()
        self._thrust_column = [row[0] for row in inverse]
        self._roll_pitch_columns = [(row[1], row[2]) for row in inverse]
        self._yaw_column = [row[3] for row in inverse]
        self._low = params.rotor_speed_min ** 2
        self._high = params.rotor_speed_max ** 2
        thrust_per_speed_squared = float(params.mixer[0].sum()) / 4.0
        self.min_thrust = 4.0 * thrust_per_speed_squared * self._low
        self.max_thrust = 4.0 * thrust_per_speed_squared * self._high

    def mix(self, thrust: float, moments) -> MixerResult:
        """Rotor speeds for the collective thrust [N] and body moments (3,) [N m]."""
        clipped = min(max(thrust, self.min_thrust), self.max_thrust)
        tau_x, tau_y, tau_z = moments
        base = [c * clipped for c in self._thrust_column]
        roll_pitch = [cx * tau_x + cy * tau_y for cx, cy in self._roll_pitch_columns]
        low, high = self._low, self._high
        roll_pitch_scale = _max_scale(base, roll_pitch, low, high)
        base = [b + roll_pitch_scale * d for b, d in zip(base, roll_pitch)]
        yaw = [c * tau_z for c in self._yaw_column]
        yaw_scale = _max_scale(base, yaw, low, high)
        # The final clip only removes rounding below/above the limits.
        speeds = tuple(math.sqrt(min(max(b + yaw_scale * d, low), high))
                       for b, d in zip(base, yaw))
        saturated = clipped != thrust or roll_pitch_scale < 1.0 or yaw_scale < 1.0
        return MixerResult(speeds, saturated)
