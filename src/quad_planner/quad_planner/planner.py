"""The planner as one object: a world's map built once, then start/goal -> waypoints (no rclpy).

    planner = Planner(load_world('config/worlds/default.json'))
    result = planner.plan(start, goal)          # PlanResult, or PlanningError with a code
    result.waypoints                            # (w, 3) [m] what the trajectory server smooths

The node, the CLI and the orchestrator all go through this class, so their timings mean the same.
"""
import dataclasses
import time
import typing

import numpy as np

from quad_planner import search
from quad_planner.config import PlannerConfig
from quad_planner.errors import PlanningError, PlanningErrorCode
from quad_planner.pruning import PRUNING_METHODS, prune
from quad_planner.search import ALGORITHMS
from quad_planner.search import plan as search_plan
from quad_world.occupancy import OccupancyMap, resolve_map_settings
from quad_world.world import World, load_world


@dataclasses.dataclass(frozen=True)
class PlanResult:
    """Everything quad_msgs/PlannerStatus reports about one successful request, and the paths."""

    start: np.ndarray
    """(3,) [m] the requested start."""
    goal: np.ndarray
    """(3,) [m] the requested goal."""
    cells: np.ndarray
    """(k, 3) int voxel indices of the grid path."""
    path: np.ndarray
    """(m, 3) [m] the full grid path: start, voxel centres, goal."""
    waypoints: np.ndarray
    """(w, 3) [m] the path after pruning, from start to goal."""
    path_length_m: float
    waypoints_length_m: float
    expanded_nodes: int
    """Voxels expanded (jps: jump points)."""
    search_memory_bytes: int
    """[B] search state the request allocated (see search.SearchResult)."""
    map_time_s: float
    """[s] wall time of building the occupancy map (once per Planner)."""
    search_time_s: float
    pruning_time_s: float
    algorithm: str
    pruning: str
    scanned_cells: int = 0
    """Voxels the scans of jump point search passed over (0 for astar and dijkstra)."""
    index_time_s: float = 0.0
    """[s] wall time of building the map's jump index (jps; once per map, 0 when the map
    already had it or another algorithm ran)."""

    @property
    def planning_time_s(self) -> float:
        """[s] search plus pruning (the map is built once, before any request)."""
        return self.search_time_s + self.pruning_time_s

    @property
    def num_path_cells(self) -> int:
        return int(self.cells.shape[0])

    @property
    def num_waypoints(self) -> int:
        return int(self.waypoints.shape[0])


def _require_choice(name: str, value: str, choices) -> str:
    if value not in choices:
        raise ValueError(f'{name} must be one of {", ".join(choices)}, got {value!r}')
    return value


class Planner:
    """A world's inflated map, built and timed once, and the search/pruning on it."""

    def __init__(self, world: World, resolution: typing.Optional[float] = None,
                 margin: typing.Optional[float] = None,
                 algorithm: str = PlannerConfig.algorithm, pruning: str = PlannerConfig.pruning):
        """Build the map of `world`; resolution/margin None take the world file's values, else
        the defaults (0.1 m, 0.2 m). OccupancyMapError (a ValueError) for unusable settings."""
        self.world = world
        self.algorithm = _require_choice('algorithm', algorithm, ALGORITHMS)
        self.pruning = _require_choice('pruning', pruning, PRUNING_METHODS)
        resolution, margin = resolve_map_settings(world, resolution, margin)
        # The first call of a numba kernel compiles it (or loads it from the disk cache); do it
        # first, so that neither the map's timing nor any request's includes it.
        self.compile_time_s = search.warm_up()
        began = time.perf_counter()
        self.map = OccupancyMap.from_world(world, resolution, margin)
        self.map_time_s = time.perf_counter() - began
        self.index_time_s = 0.0
        if self.algorithm == 'jps':  # its index is part of getting the map ready
            began = time.perf_counter()
            search.jump_index(self.map)
            self.index_time_s = time.perf_counter() - began

    @classmethod
    def from_config(cls, config: PlannerConfig, world: typing.Optional[World] = None):
        """The planner `config` describes; its world_file is loaded unless `world` is given
        (WorldFileError naming the file)."""
        if world is None:
            world = load_world(config.world_file)
        return cls(world, config.map_resolution, config.map_margin, config.algorithm,
                   config.pruning)

    def update_map(self, world: World, changed_blocks) -> None:
        """Make `world` (this planner's world with `changed_blocks` added or removed) the
        planner's: the map updated where those blocks reach (OccupancyMap.updated), and so is
        its jump index if it has one."""
        updated = self.map.updated(world, changed_blocks)
        search.carry_jump_index(self.map, updated, self.map.update_regions(changed_blocks))
        self.world, self.map = world, updated

    def plan(self, start, goal, algorithm: typing.Optional[str] = None,
             pruning: typing.Optional[str] = None) -> PlanResult:
        """Waypoints from `start` to `goal` [m] (3,); PlanningError whose code says which check
        failed (goal not finite, out of bounds, occupied, unreachable)."""
        algorithm = self.algorithm if algorithm is None else algorithm
        pruning = self.pruning if pruning is None else pruning
        _require_choice('algorithm', algorithm, ALGORITHMS)
        _require_choice('pruning', pruning, PRUNING_METHODS)
        start = np.asarray(start, dtype=np.float64)
        goal = np.asarray(goal, dtype=np.float64)
        if start.shape != (3,) or goal.shape != (3,):
            raise PlanningError(PlanningErrorCode.INVALID_GOAL,
                                f'start and goal must be 3 coordinates, got shapes '
                                f'{start.shape} and {goal.shape}')
        index_time_s = 0.0
        if algorithm == 'jps' and not search.has_jump_index(self.map):  # a new (updated) map
            began = time.perf_counter()
            search.jump_index(self.map)
            index_time_s = time.perf_counter() - began
        found = search_plan(self.map, start, goal, algorithm)
        reduced = prune(self.map, found.points, pruning)
        return PlanResult(
            start=start.copy(), goal=goal.copy(), cells=found.cells, path=found.points,
            waypoints=reduced.waypoints, path_length_m=found.length_m,
            waypoints_length_m=reduced.length_m, expanded_nodes=found.expanded_nodes,
            search_memory_bytes=found.search_memory_bytes, map_time_s=self.map_time_s,
            search_time_s=found.time_s, pruning_time_s=reduced.time_s, algorithm=algorithm,
            pruning=pruning, scanned_cells=found.scanned_cells, index_time_s=index_time_s)
