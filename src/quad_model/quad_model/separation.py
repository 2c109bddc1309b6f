"""How close two vehicles of a swarm may come: the downwash ellipsoid (pure: no ROS).

Two vehicles conflict when one's centre enters the other's ellipsoid, an axis-aligned ellipsoid
in the world frame (`map`, ENU) with radii (r_xy, r_xy, r_z). It is tall because a rotor's
downwash reaches far below it: the model of Crazyswarm (Preiss et al., ICRA 2017) and of Hönig et
al., "Trajectory Planning for Quadrotor Swarms" (T-RO 2018), whose radii are the defaults. The
normalised distance of two centres p, q is |diag(1/r) (p - q)|: >= 1 is separated, < 1 a conflict
(for the simulator, a collision of both vehicles). One model serves the simulator's collision
check, the planner's deconfliction and the report's figures, set once for the graph.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from quad_config.fields import documented, from_mapping, require_positive


@dataclasses.dataclass(frozen=True)
class SeparationModel:
    """The downwash ellipsoid around each vehicle's centre, world-frame axis-aligned."""

    radius_xy: float = documented(
        0.12, '[m] ellipsoid radius along map x and y (Crazyswarm, Hönig et al. T-RO 2018)')
    radius_z: float = documented(
        0.3, '[m] ellipsoid radius along map z: the downwash below a rotor (same sources)')

    def __post_init__(self):
        require_positive(self, 'radius_xy', 'radius_z')

    @classmethod
    def from_mapping(cls, values, where: str = 'separation') -> 'SeparationModel':
        """From a YAML mapping of these fields; ConfigError naming `where` and the field."""
        return from_mapping(cls, values, where)

    @property
    def radii(self) -> np.ndarray:
        """(3,) [m] the radii along map x, y and z."""
        return np.array([self.radius_xy, self.radius_xy, self.radius_z])

    def normalised_distance(self, offset) -> np.ndarray:
        """[1] the normalised distance of offsets q - p, shape (..., 3) -> (...): < 1 conflicts."""
        return np.linalg.norm(np.asarray(offset, dtype=float) / self.radii, axis=-1)

    def closest_pair(self, positions) -> tuple:
        """(i, j, normalised distance) of the closest two of (n, 3) [m] positions, n >= 2."""
        positions = np.asarray(positions, dtype=float)
        count = len(positions)
        if count < 2:
            raise ValueError(f'a closest pair needs two positions or more, got {count}')
        distance = self.normalised_distance(positions[:, None, :] - positions[None, :, :])
        distance[np.diag_indices(count)] = np.inf
        i, j = np.unravel_index(np.argmin(distance), distance.shape)
        i, j = min(i, j), max(i, j)
        return int(i), int(j), float(distance[i, j])
