"""Options of the planner, shared by the node (ROS parameters), the CLI and in-process users
(no rclpy). Documented in config/planner.yaml under the node name `quad_planner`."""
import dataclasses
import math

from quad_config.fields import documented, require, require_choice, require_positive
from quad_planner.pruning import PRUNING_METHODS
from quad_planner.search import ALGORITHMS


@dataclasses.dataclass(frozen=True)
class PlannerConfig:
    world_file: str = documented(
        '', 'world JSON (MEAM 620 / rotorpy format) the map is built from; required by the node')
    resolution: float = documented(
        0.0, "[m] voxel edge of the occupancy map; 0 = the world file's 'resolution', else 0.1")
    margin: float = documented(
        -1.0, "[m] obstacles are inflated by this (voxel centres closer are occupied); "
        "negative = the world file's 'margin', else 0.2")
    algorithm: str = documented(
        'jps', "'jps' (jump point search: A* over the voxels where a cheapest path may turn, "
        "scanning straight between them; the fastest on every shipped world and the large "
        "ones, docs/planning-at-scale.md), 'astar' (3-D octile heuristic) or 'dijkstra' (no "
        "heuristic); the same path cost")
    pruning: str = documented(
        'line-of-sight', "waypoint reduction: 'line-of-sight', 'every-third' (the seed paper's) "
        "or 'none'")
    frame_id: str = documented(
        'map', 'frame of goals, odometry, the planned path and the markers')
    odometry_timeout_s: float = documented(
        2.0, '[s] wall time a goal waits for the next /odom (its start) before it fails with '
        'ERROR_NO_ODOMETRY; the node listens to /odom only while a goal waits')
    latency_budget_s: float = documented(
        0.05, '[s] wall time a replan may take from its trigger to the trajectory in force: its '
        'switch time is now plus this at the sim rate measured (sim seconds per wall second); '
        'the least budget, widened by budget_margin')
    budget_margin: float = documented(
        2.0, 'the budget is at least this many times the slowest of the last 10 plans, from '
        'the request to their trajectory arriving (2: as much again to spare, for the '
        'scheduling jitter of a loaded machine)')
    max_attempts: int = documented(
        3, 'plans tried for a new goal when they miss their switch time (each retry doubles '
        'the budget); then the old trajectory goes on and the status says so. A replan around '
        'a changed map is not retried: when late, the vehicle brakes, then plans again')

    def __post_init__(self):
        require(math.isfinite(self.resolution) and self.resolution >= 0,
                f"resolution must be a finite number >= 0 (0: the world file's), "
                f'got {self.resolution!r}')
        require(math.isfinite(self.margin),
                f'margin must be a finite number (negative: the world file\'s), '
                f'got {self.margin!r}')
        require_choice(self, 'algorithm', ALGORITHMS)
        require_choice(self, 'pruning', PRUNING_METHODS)
        require(bool(self.frame_id), 'frame_id must not be empty')
        require(math.isfinite(self.odometry_timeout_s) and self.odometry_timeout_s > 0,
                f'odometry_timeout_s must be a finite number > 0, got {self.odometry_timeout_s!r}')
        require_positive(self, 'latency_budget_s')
        require(math.isfinite(self.budget_margin) and self.budget_margin >= 1.0,
                f'budget_margin must be a finite number >= 1, got {self.budget_margin!r}')
        require(self.max_attempts >= 1, f'max_attempts must be >= 1, got {self.max_attempts}')

    @property
    def map_resolution(self):
        """[m] the resolution to build with, None for the world file's (the parameter's 0)."""
        return self.resolution if self.resolution > 0 else None

    @property
    def map_margin(self):
        """[m] the margin to build with, None for the world file's (a negative parameter)."""
        return self.margin if self.margin >= 0 else None
