"""The wind: a constant mean plus Dryden turbulence (pure numpy/scipy, seeded, no rclpy).

Turbulence follows the Dryden forms of MIL-HDBK-1797 (the low-altitude model, as in MIL-F-8785C
with its length scales halved for v and w), with V the speed of the turbulence past the vehicle
(frozen turbulence: the mean wind's, at least `turbulence_min_airspeed`):

    H_u(s) = sigma_u sqrt(2 L_u / (pi V)) / (1 + L_u s / V)
    H_v(s) = sigma_v sqrt(2 L_v / (pi V)) (1 + 2 sqrt(3) L_v s / V) / (1 + 2 L_v s / V)^2
    H_w(s) = sigma_w sqrt(2 L_w / (pi V)) (1 + 2 sqrt(3) L_w s / V) / (1 + 2 L_w s / V)^2

with, at the altitude h [ft] (clamped to the handbook's 10-1000 ft), L_w = h / 2,
L_u = 2 L_v = h / (0.177 + 0.000823 h)^1.2 and sigma_w = sigma_u (0.177 + 0.000823 h)^0.4;
sigma_u = sigma_v is the `turbulence` option. u is along the mean wind's horizontal direction
(world x without one), v horizontal across it, w vertical. Each filter is driven by white noise
of intensity pi (the handbook's spectra are one-sided in rad/s) and discretised exactly
(matrix exponential, Van Loan's noise covariance) at the control period, so the gusts have the
handbook's spectrum and variance sigma^2 at any rate, and start from their stationary
distribution. The same seed gives the same wind.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import scipy.linalg
import scipy.signal

from quad_config.fields import documented, require, require_non_negative, require_positive

FEET_PER_METRE = 1.0 / 0.3048
_ALTITUDE_RANGE_FT = (10.0, 1000.0)  # MIL-HDBK-1797's low-altitude model
_NOISE_INTENSITY = math.pi           # one-sided spectra in rad/s: variance = sigma^2


@dataclasses.dataclass(frozen=True)
class WindConfig:
    """The wind of the simulator (parameters of the quad_sim node, quad-fly --wind-speed,
    --turbulence and --seed)."""

    wind_speed: tuple[float, ...] = documented(
        (0.0, 0.0, 0.0), '[m/s] x, y, z of the mean wind, world frame (the air\'s velocity)')
    turbulence: float = documented(
        0.0, '[m/s] sigma_u = sigma_v of the Dryden gusts (MIL-HDBK-1797); 0: no turbulence')
    turbulence_altitude: float = documented(
        2.0, '[m] altitude h of the Dryden length scales (clamped to the handbook\'s 10-1000 ft; '
             "rotorpy's DrydenGust uses 2 m)")
    turbulence_min_airspeed: float = documented(
        1.0, '[m/s] least speed V of the turbulence past the vehicle in the Dryden filters '
             "(the mean wind's speed when larger; rotorpy's DrydenGust uses 1 m/s)")
    seed: int = documented(0, 'seed of the turbulence and the odometry noise: equal seeds repeat')

    def __post_init__(self):
        require(len(self.wind_speed) == 3 and all(math.isfinite(v) for v in self.wind_speed),
                f'wind_speed must be three finite numbers [m/s], got {self.wind_speed!r}')
        require(math.isfinite(self.turbulence), 'turbulence must be finite')
        require_non_negative(self, 'turbulence')
        require_positive(self, 'turbulence_altitude', 'turbulence_min_airspeed')
        require(self.seed >= 0, f'seed must be >= 0, got {self.seed}')

    @property
    def calm(self) -> bool:
        return self.turbulence == 0.0 and not any(self.wind_speed)

    def summary(self) -> dict:
        """The settings as plain data (for reports)."""
        return {'wind_speed_m_s': [float(v) for v in self.wind_speed],
                'turbulence_m_s': float(self.turbulence), 'seed': int(self.seed)}


def dryden_scales(altitude_m: float, sigma: float) -> tuple:
    """((L_u, L_v, L_w) [m], (sigma_u, sigma_v, sigma_w) [m/s]) of MIL-HDBK-1797's low-altitude
    model at `altitude_m` (clamped to 10-1000 ft)."""
    low, high = _ALTITUDE_RANGE_FT
    h = min(max(altitude_m * FEET_PER_METRE, low), high)
    factor = 0.177 + 0.000823 * h
    length_u = h / factor ** 1.2
    lengths_ft = (length_u, length_u / 2.0, h / 2.0)
    return (tuple(v / FEET_PER_METRE for v in lengths_ft),
            (sigma, sigma, sigma * factor ** 0.4))


def dryden_filters(altitude_m: float, sigma: float, airspeed: float) -> list:
    """The three shaping filters (numerator, denominator) in s, longitudinal first."""
    (lu, lv, lw), (su, sv, sw) = dryden_scales(altitude_m, sigma)
    filters = [([su * math.sqrt(2 * lu / (math.pi * airspeed))], [lu / airspeed, 1.0])]
    for length, s in ((lv, sv), (lw, sw)):
        gain = s * math.sqrt(2 * length / (math.pi * airspeed))
        tau = 2 * length / airspeed
        filters.append(([gain * 2 * math.sqrt(3) * length / airspeed, gain],
                        [tau * tau, 2 * tau, 1.0]))
    return filters


def _discretise(numerator, denominator, period_s: float):
    """(transition, noise factor, output row, stationary covariance) of one filter."""
    a, b, c, d = scipy.signal.tf2ss(numerator, denominator)
    require(not np.any(d), 'a Dryden filter must be strictly proper')
    n = a.shape[0]
    q = _NOISE_INTENSITY * (b @ b.T)
    # Van Loan: expm([[-A, Q], [0, A^T]] dt) holds Phi^T and Phi^-1 Q_d.
    block = np.block([[-a, q], [np.zeros((n, n)), a.T]]) * period_s
    exponential = scipy.linalg.expm(block)
    transition = exponential[n:, n:].T
    noise = transition @ exponential[:n, n:]
    noise = 0.5 * (noise + noise.T)
    stationary = scipy.linalg.solve_continuous_lyapunov(a, -q)
    return transition, np.linalg.cholesky(noise + 1e-300 * np.eye(n)), c[0], stationary


class Wind:
    """The wind one control period at a time: `advance()` returns the wind [m/s, world frame]
    for the next period (held over it by the simulator); `current` is the last one."""

    def __init__(self, config: WindConfig, period_s: float, rng: np.random.Generator):
        require(period_s > 0, f'wind period must be > 0 s, got {period_s}')
        self.config = config
        self.period_s = period_s
        self._mean = np.array(config.wind_speed, dtype=np.float64)
        self._rng = rng
        self.current = tuple(float(v) for v in self._mean)
        self._transition = None
        if config.turbulence > 0:
            airspeed = max(float(np.linalg.norm(self._mean)), config.turbulence_min_airspeed)
            parts = [_discretise(numerator, denominator, period_s) for numerator, denominator
                     in dryden_filters(config.turbulence_altitude, config.turbulence, airspeed)]
            # One block-diagonal system of the three filters: one product per period.
            self._transition = scipy.linalg.block_diag(*(part[0] for part in parts))
            self._noise = scipy.linalg.block_diag(*(part[1] for part in parts))
            outputs = scipy.linalg.block_diag(*(part[2][np.newaxis, :] for part in parts))
            self._output = _gust_axes(self._mean) @ outputs
            stationary = scipy.linalg.block_diag(*(part[3] for part in parts))
            self._size = self._transition.shape[0]
            self._state = np.linalg.cholesky(stationary) @ rng.standard_normal(self._size)
            self.current = tuple((self._mean + self._output @ self._state).tolist())

    def advance(self) -> tuple:
        """The wind of the next period: the mean plus the gusts one period on."""
        if self._transition is None:
            return self.current
        self._state = (self._transition @ self._state
                       + self._noise @ self._rng.standard_normal(self._size))
        self.current = tuple((self._mean + self._output @ self._state).tolist())
        return self.current


def _gust_axes(mean: np.ndarray) -> np.ndarray:
    """3x3 with columns u (along the mean wind's horizontal direction, else world x), v
    (horizontal, across it) and w (vertical)."""
    horizontal = math.hypot(mean[0], mean[1])
    u = (mean[0] / horizontal, mean[1] / horizontal) if horizontal > 0 else (1.0, 0.0)
    return np.array([[u[0], -u[1], 0.0], [u[1], u[0], 0.0], [0.0, 0.0, 1.0]])
