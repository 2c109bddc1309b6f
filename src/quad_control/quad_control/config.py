"""Configuration of the controller: gains and law (`ControllerGains`) and the node's own options
(`ControllerNodeConfig`). Both are read from the `quad_control` section of config/controller.yaml.

Gain sources: K_p = w^2 and K_v = 2 zeta w per loop, zeta = 0.9, with w = 4 rad/s (x, y) and
5.5 rad/s (z) for the position; the inertia-scaled attitude gains with w = 25 rad/s (roll, pitch)
and 10 rad/s (yaw): a factor ~6 of time-scale separation between the loops, far below the
500 Hz control rate, and inside the rotors' authority for a 30 deg tilt. Sampled and coupled, the
closed loop around hover has its least damped pole at zeta ~0.7 and its slowest at -3.6 rad/s
(tests/quad_control/test_stability.py).

The defaults are for the lag-free MEAM 620 vehicle (the issue's default). With a motor lag as
long as rotorpy's 72 ms (the crazyflie preset, config/vehicles/crazyflie.yaml) the 25 rad/s
attitude loop is unstable: config/controller_crazyflie.yaml sets attitude_gain [400, 400, 100]
and angular_rate_gain [50, 50, 25] (close to rotorpy's own kp_att 310, kd_att 57), stable but
lightly damped (zeta ~0.1: a first-order lag of that size limits a PD attitude loop).
"""
from __future__ import annotations

import dataclasses
import math

from quad_common.decimation import view_rate_field
from quad_config.fields import (ConfigError, documented, from_mapping, require, require_choice,
                                require_non_negative, require_positive)
from quad_config.files import read_ros_parameters
from quad_model.vehicle import vehicle_field

GEOMETRIC_LAW = 'geometric'
SEED_LAW = 'seed'
LAWS = (GEOMETRIC_LAW, SEED_LAW)


def _require_positive_triple(config, *names: str) -> None:
    for name in names:
        value = getattr(config, name)
        require(len(value) == 3 and all(math.isfinite(v) and v > 0 for v in value),
                f'{name} must be three finite numbers > 0 (x, y, z), got {value!r}')


@dataclasses.dataclass(frozen=True)
class ControllerGains:
    """Gains and options of SE3Controller. Per-axis tuples are (x, y, z) of the world frame
    for position and of the body frame for attitude."""

    law: str = documented(
        GEOMETRIC_LAW,
        "'geometric': Lee et al. 2010 with inertia-scaled gains, w x Jw and the feed-forward "
        "of body rates and angular acceleration from jerk, snap and yaw rate; 'seed': the "
        "seed's plain eq. (15) moment law tau = -K_R e_R - K_w w (kept for comparison)")
    position_gain: tuple[float, ...] = documented(
        (16.0, 16.0, 30.0), '[1/s^2] K_p, mass-normalised: acceleration per metre of error')
    velocity_gain: tuple[float, ...] = documented(
        (7.2, 7.2, 10.0), '[1/s] K_v, mass-normalised: acceleration per m/s of error')
    attitude_gain: tuple[float, ...] = documented(
        (625.0, 625.0, 100.0),
        '[1/s^2] K_R of the geometric law, scaled by the inertia: angular acceleration per '
        'unit of attitude error e_R')
    angular_rate_gain: tuple[float, ...] = documented(
        (45.0, 45.0, 18.0),
        '[1/s] K_w of the geometric law, scaled by the inertia: angular acceleration per '
        'rad/s of body-rate error')
    seed_attitude_gain: tuple[float, ...] = documented(
        (8.9375e-3, 8.9375e-3, 2.89e-3),
        '[N m] K_R of the seed law, a moment per unit of e_R (defaults: the geometric gains '
        'times the MEAM 620 inertia, so that a comparison isolates the structure of the law)')
    seed_angular_rate_gain: tuple[float, ...] = documented(
        (6.435e-4, 6.435e-4, 5.202e-4),
        '[N m s/rad] K_w of the seed law, a moment per rad/s of body rate (defaults as above)')
    max_tilt: float = documented(
        1.0472, '[rad] largest angle of the desired thrust axis from vertical (60 deg): large '
        'position errors cannot ask the vehicle to tip over; the vertical demand has priority')
    min_force_norm: float = documented(
        1e-3, '[m/s^2] below this desired mass-normalised force (commanded free fall) the '
        'desired thrust axis stays the current body z axis')
    min_heading_norm: float = documented(
        1e-3, '[-] below this |b3_d x c1| (thrust axis almost along the yaw heading) the heading '
        'comes from the current body x axis')
    integral: bool = documented(
        True, 'integral action: a disturbance-acceleration estimate d = K_i * integral of the '
        'position error over the stateful steps compute(state, reference, t), subtracted from '
        'the desired force (removes the steady offset of a wind or a model error); '
        'anti-windup: not integrated while the force is limited or the rotors saturate, and '
        'bounded per axis by integral_limit; kept (bounded) across trajectories, since the '
        'wind does not change with the trajectory; SE3Controller.reset() clears it')
    integral_gain: tuple[float, ...] = documented(
        (12.0, 12.0, 30.0), '[1/s^3] K_i per world axis: acceleration per metre-second of '
        'position error (the PID loop s^3 + K_v s^2 + K_p s + K_i; tests/quad_control/'
        'test_stability.py checks its poles)')
    integral_limit: tuple[float, ...] = documented(
        (3.0, 3.0, 3.0), '[m/s^2] bound of the disturbance estimate per world axis (3 m/s^2: '
        "ten times the Crazyflie's rotor drag in a 2 m/s wind)")
    integral_error_band: float = documented(
        0.1, '[m] integrate only while |e_p| is below this: a large error is a transient (a '
        'recovery, a fall) for the PD terms, not a steady disturbance (conditional '
        'integration, a second anti-windup)')
    drag_compensation: bool = documented(
        True, 'rotor-drag feed-forward (Faessler, Franchi & Scaramuzza 2018, RA-L "Differential '
        'flatness of quadrotor dynamics subject to rotor drag"): adds (sum of rotor speeds) '
        'R diag(k_d, k_d, k_z) R^T v_d / m, the drag of the vehicle\'s rotors at the reference '
        'velocity, to the desired force; no effect for a vehicle without rotor drag')
    motor_lag_compensation: bool = documented(
        True, 'motor-lag lead: the thrust command leads by tau du1/dt = m tau (f / |f|) . j_d, '
        'the thrust rate of the reference times the motor time constant tau, so that a '
        'first-order rotor lag delivers the reference\'s thrust on time (to first order; the '
        'moments are not led: their rate would need the fifth derivative); no effect for a '
        'vehicle without motor lag')

    def __post_init__(self):
        require_choice(self, 'law', LAWS)
        _require_positive_triple(self, 'position_gain', 'velocity_gain', 'attitude_gain',
                                 'angular_rate_gain', 'seed_attitude_gain',
                                 'seed_angular_rate_gain', 'integral_gain', 'integral_limit')
        require_positive(self, 'min_force_norm', 'min_heading_norm', 'integral_error_band')
        require(0.0 < self.max_tilt < math.pi / 2,
                f'max_tilt must be in (0, pi/2) rad, got {self.max_tilt!r}')


@dataclasses.dataclass(frozen=True)
class ControllerNodeConfig:
    """Options of the quad_control node beyond the gains."""

    vehicle: str = vehicle_field()
    require_vehicle_description: bool = documented(
        True, 'command the rotors only once /vehicle_description has come and matches the '
        "vehicle (a mismatch is refused either way); false: fly unchecked until one comes, for "
        'a simulator or vehicle that publishes none')
    switch_tolerance_m: float = documented(
        0.01, '[m] a trajectory must start this close to the reference at its switch time when '
        'one is in force, else it is dropped (replans start exactly there)')
    switch_tolerance_mps: float = documented(
        0.05, '[m/s] the same for the velocity')
    map_frame: str = documented('map', 'world frame of /odom, /reference and /tracking_error')
    base_frame: str = documented('base_link', 'body frame, child frame of /reference')
    status_period_s: float = documented(
        1.0, '[s] sim time between periodic /control/status messages (changes are immediate)')
    reference_marker_rate_hz: float = documented(
        50.0, '[Hz of sim time] rate of /reference_marker, the reference position drawn for '
              'viewers (decimated: lock-step pays a comparison per step); 0: none')
    # The copies of /cmd_rotor_speeds, /reference and /tracking_error for viewers
    # (quad_common.view_copies).
    view_rate_hz: float = view_rate_field()
    vehicles: tuple[str, ...] = documented(
        (), "namespaces of the swarm's vehicles this node controls, one law each ('cf1', "
            "'cf2': /cf1/odom in, /cf1/cmd_rotor_speeds out, ...); empty: the one vehicle of a "
            'one-vehicle world, on the global topics')
    vehicle_presets: tuple[str, ...] = documented(
        (), "each of `vehicles`' preset or vehicle file, in the same order (a world's "
            "per-vehicle `vehicle`); empty: `vehicle` for every one")

    def __post_init__(self):
        require(bool(self.map_frame) and bool(self.base_frame),
                'map_frame and base_frame must not be empty')
        require_non_negative(self, 'status_period_s', 'reference_marker_rate_hz',
                             'view_rate_hz')
        require_positive(self, 'switch_tolerance_m', 'switch_tolerance_mps')
        require(all(name and '/' not in name for name in self.vehicles)
                and len(set(self.vehicles)) == len(self.vehicles),
                f'vehicles must be distinct namespace names without "/", got {self.vehicles}')
        require(not self.vehicle_presets or len(self.vehicle_presets) == len(self.vehicles),
                f'vehicle_presets must be empty or one per vehicle ({len(self.vehicles)}), got '
                f'{len(self.vehicle_presets)}')

    def served_vehicles(self) -> list:
        """(namespace, vehicle preset or file) of each vehicle served: [(None, vehicle)] for
        the one vehicle of global topics."""
        if not self.vehicles:
            return [(None, self.vehicle)]
        presets = self.vehicle_presets or (self.vehicle,) * len(self.vehicles)
        return list(zip(self.vehicles, presets))


def load_controller_config(path, node_name: str = 'quad_control'
                           ) -> tuple[ControllerGains, ControllerNodeConfig]:
    """Gains and node options from a ROS --params-file YAML section (unknown keys rejected)."""
    mapping = {k: v for k, v in read_ros_parameters(path, node_name).items()
               if k != 'use_sim_time'}
    node_keys = {f.name for f in dataclasses.fields(ControllerNodeConfig)}
    node_part = {k: v for k, v in mapping.items() if k in node_keys}
    gains_part = {k: v for k, v in mapping.items() if k not in node_keys}
    gains = from_mapping(ControllerGains, gains_part, str(path))
    return gains, from_mapping(ControllerNodeConfig, node_part, str(path))


__all__ = ['ConfigError', 'ControllerGains', 'ControllerNodeConfig', 'GEOMETRIC_LAW', 'LAWS',
           'SEED_LAW', 'load_controller_config']
