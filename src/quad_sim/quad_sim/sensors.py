"""What /odom measures: the true state with motion-capture-like noise and latency (pure, seeded).

White Gaussian noise of the given one-sided densities up to the Nyquist frequency of the odometry
rate f, i.e. a per-sample standard deviation density * sqrt(f / 2) (rotorpy's MotionCapture
convention): on the position and the world-frame velocity, on the attitude as a rotation vector
in the body frame, and on the body rates. The latency delivers the measurement taken a whole
number of control periods earlier (the message's stamp stays the delivery time: the consumer
sees a late measurement, as from a real tracker). Ground truth is published apart.
"""
from __future__ import annotations

import collections
import dataclasses
import math

import numpy as np

from quad_config.fields import documented, require, require_non_negative

# rotorpy's MotionCapture defaults (rotorpy/sensors/external_mocap.py): 'pos_noise_density',
# 'att_noise_density', 'vel_noise_density', 'rate_noise_density'; what quad-fly --odom-noise
# mocap sets.
MOCAP_DENSITIES = {'position_noise_density': 5e-4, 'attitude_noise_density': 5e-4,
                   'velocity_noise_density': 5e-3, 'angular_velocity_noise_density': 5e-4}


@dataclasses.dataclass(frozen=True)
class OdometryNoiseConfig:
    """Noise and latency of /odom (parameters of the quad_sim node; all 0: /odom is the truth)."""

    position_noise_density: float = documented(0.0, '[m/sqrt(Hz)] position, world frame')
    attitude_noise_density: float = documented(
        0.0, '[rad/sqrt(Hz)] attitude, a rotation vector in the body frame')
    velocity_noise_density: float = documented(0.0, '[m/s/sqrt(Hz)] velocity, world frame')
    angular_velocity_noise_density: float = documented(0.0, '[rad/s/sqrt(Hz)] body rates')
    latency_periods: int = documented(
        0, '[control periods] /odom carries the state measured this many periods earlier')

    def __post_init__(self):
        names = ('position_noise_density', 'attitude_noise_density', 'velocity_noise_density',
                 'angular_velocity_noise_density')
        require(all(math.isfinite(getattr(self, n)) for n in names),
                'odometry noise densities must be finite')
        require_non_negative(self, *names, 'latency_periods')

    @property
    def exact(self) -> bool:
        return self.latency_periods == 0 and not any(self.densities)

    @property
    def densities(self) -> tuple:
        return (self.position_noise_density, self.attitude_noise_density,
                self.velocity_noise_density, self.angular_velocity_noise_density)

    def summary(self) -> dict:
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}


class OdometrySensor:
    """Turns the true rigid body (13 floats: position, world velocity, quaternion x y z w, body
    rates) into the measured one, one control period at a time."""

    def __init__(self, config: OdometryNoiseConfig, rate_hz: float, rng: np.random.Generator):
        self.config = config
        scale = math.sqrt(rate_hz / 2.0)
        self._sigmas = tuple(d * scale for d in config.densities)
        self._noisy = any(self._sigmas)
        self._rng = rng
        self._queue = collections.deque(maxlen=config.latency_periods + 1)

    def reset(self) -> None:
        """Forget the delayed measurements (the vehicle was put back)."""
        self._queue.clear()

    def measure(self, rigid_body: list) -> list:
        """The measurement to publish now, given the true state now (13 floats, a new list).

        Until `latency_periods` states were seen, the oldest one seen is delivered."""
        if self.config.exact:
            return rigid_body
        self._queue.append(self._noisy_copy(rigid_body) if self._noisy else list(rigid_body))
        return self._queue[0]

    def _noisy_copy(self, body: list) -> list:
        position, attitude, velocity, rates = self._sigmas
        noise = self._rng.standard_normal(12)
        out = list(body)
        for i in range(3):
            out[i] += position * noise[i]
            out[3 + i] += velocity * noise[3 + i]
            out[10 + i] += rates * noise[9 + i]
        if attitude:
            out[6:10] = _perturbed(body[6:10], attitude * noise[6:9])
        return out


def _perturbed(quaternion, rotation_vector) -> list:
    """q (x) exp(theta / 2): `quaternion` (x, y, z, w) turned by a body-frame rotation vector."""
    angle = float(np.linalg.norm(rotation_vector))
    if angle == 0.0:
        return list(quaternion)
    axis = rotation_vector / angle
    s, c = math.sin(angle / 2), math.cos(angle / 2)
    bx, by, bz, bw = axis[0] * s, axis[1] * s, axis[2] * s, c
    x, y, z, w = quaternion
    return [w * bx + x * bw + y * bz - z * by,
            w * by - x * bz + y * bw + z * bx,
            w * bz + x * by - y * bx + z * bw,
            w * bw - x * bx - y * by - z * bz]
