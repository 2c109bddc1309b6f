"""The deconfliction's settings, each with its unit and why it has its value (pure: no ROS)."""
from __future__ import annotations

import dataclasses

from quad_config.fields import documented, from_mapping, require_non_negative, require_positive


@dataclasses.dataclass(frozen=True)
class DeconflictionConfig:
    """How the swarm is planned: the lattice, its timing, the envelopes and the budgets."""

    lattice_spacing_m: float = documented(
        0.25, '[m] distance between lattice nodes (rounded to whole voxels of the map): about '
        'twice the downwash ellipsoid\'s horizontal radius, so two vehicles pass on neighbouring '
        'nodes, and coarse enough that a 16-vehicle search stays within milliseconds')
    cruise_speed_mps: float = documented(
        0.8, '[m/s] speed of an axis-aligned lattice move (one node per tick); diagonal moves '
        'are up to sqrt(3) faster: 1.13 m/s on the horizontal diagonals a swarm mostly flies, '
        'under the trajectory server\'s 1.5 m/s limit (the smoothing overshoots it: see '
        'docs/deconfliction.md)')
    smoothing_allowance_m: float = documented(
        0.05, '[m] what the smooth trajectory may depart from the lattice polyline, added to the '
        'envelope with half a diagonal move (each repair round grows it)')
    allowance_growth: float = documented(
        1.6, '[-] factor on the whole envelope growth per repair round')
    max_repairs: int = documented(
        2, 'search rounds with a grown envelope after the smooth trajectory of a path conflicted')
    max_run_ticks: int = documented(
        4, '[ticks] a waypoint at least this often along a straight run, so the smooth '
        'trajectory keeps the reserved schedule (the repair takes every node)')
    length_weight: float = documented(
        0.1, '[ticks per node length] cost of the distance flown beside the arrival tick: '
        'among equally early plans the shortest, and no zig-zag for a tenth of a tick')
    ramp_ticks: int = documented(
        3, '[ticks] no waypoint this close to either end of a plan: the search\'s moves take '
        'full speed at once, the smooth trajectory needs time to speed up from rest and slow '
        'down to it')
    slack_ticks: int = documented(
        60, '[ticks] the search horizon beyond the others\' last motion and three times the '
        'straight-line ticks to the goal')
    max_expansions: int = documented(
        400_000, 'space-time states a search may expand before it gives up')
    budget_s: float = documented(
        5.0, '[s] wall time of a plan or replan of the swarm; when it runs out, the vehicles '
        'without a plan hold')
    max_restarts: int = documented(
        3, 'times the priority order is restarted with the failed vehicles first')
    stop_deceleration_mps2: float = documented(
        1.5, '[m/s^2] how hard a moving vehicle that must hold brakes (half the trajectory '
        'server\'s 3 m/s^2 acceleration limit, as its own stops)')
    max_speed_mps: float = documented(
        1.5, '[m/s] speed limit of a plan from rest (the trajectory server\'s max_speed_mps): '
        'the whole swarm\'s plan is slowed uniformly to meet it, which keeps every separation')
    max_acceleration_mps2: float = documented(
        3.0, '[m/s^2] acceleration limit, applied like max_speed_mps (the trajectory server\'s)')
    obstacle_spacing_fraction: float = documented(
        0.25, '[voxel edges] sample spacing of the obstacle check of every smooth trajectory '
        '(quad_world.collision, the trajectory server\'s default)')

    def __post_init__(self):
        require_positive(self, 'lattice_spacing_m', 'cruise_speed_mps', 'allowance_growth',
                         'max_run_ticks', 'slack_ticks', 'max_expansions', 'budget_s',
                         'stop_deceleration_mps2', 'obstacle_spacing_fraction', 'max_speed_mps',
                         'max_acceleration_mps2')
        require_non_negative(self, 'smoothing_allowance_m', 'max_repairs', 'max_restarts',
                             'length_weight', 'ramp_ticks')

    @classmethod
    def from_mapping(cls, values, where: str = 'deconfliction') -> 'DeconflictionConfig':
        """From a YAML mapping of these fields; ConfigError naming `where` and the field."""
        return from_mapping(cls, values, where)
