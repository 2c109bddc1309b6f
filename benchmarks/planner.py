"""Benchmark of the planner: map build, search, memory, the planning chain and the graph's
start-up, each with baselines measured in the same run.

Shipped worlds (config/worlds/*.json, what users fly; each from its start to its goal on its map
as the planner builds it): A* and jump point search against today's implementation (below),
interleaved in the same run, expanded nodes and path costs (must be equal); target: not slower
than today's on any.

Small scenes (the search's speed against a textbook A*):
1. dense5: a dense 5 x 5 x 5 m block field at 0.1 m (50^3 voxels), corner to corner;
2. default: config/worlds/default.json, from its start to its goal;
3. grid100: a 10 x 10 x 10 m scene at 0.1 m (100^3 voxels), corner to corner.
Per scene: the compiled A*, jump point search and Dijkstra (best of several runs after the
kernels are loaded)
against a textbook A* with heapq, dicts and the same graph (26 neighbours without corner cutting,
Euclidean costs and heuristic), expanded nodes, path costs (must be equal), line-of-sight pruning;
on dense5 also scipy.sparse.csgraph's Dijkstra on the same graph built explicitly.

Large worlds (issue 13), generated here, seeded (no world file is shipped for them):
4. open: 30 x 30 x 10.5 m at 0.1 m (9.45 M voxels): a 2 x 2 m column and eight pillars in open
   space, start and goal far apart across it;
5. city: 50 x 50 x 10 m at 0.1 m (25 M voxels): 218 buildings on a 15 x 15 grid of lots with
   1.2 m streets, 2 to 10 m tall, crossed corner to corner at 5 m (half the height).
Baselines: scipy's Euclidean distance transform of the same grid (what today's map build runs),
and today's implementation, kept in tests/ (quad_world/reference_map.py: the EDT map;
quad_planner/reference_search.py: A* with the Euclidean heuristic and a dense state). Measured:
the map build, the jump index, A* and jump point search (expanded nodes; for jps jump points,
and the cells its scans passed). Targets, for each algorithm: map build (and map and index)
<= 0.1x and search <= 0.05x the EDT time, expanded nodes <= 50 k (open) and <= 200 k (city). On
the city also, with the planner's default algorithm: the whole planning chain (map, search,
pruning, min-snap, repair) within 1 s; peak RSS of quad-plan <= 600 MB against today's map and
search in the same kind of process; the same crossing at 8 m (over most roofs, both algorithms);
the incremental map update (a building removed, a box added; also on the default world) against
a full rebuild, now and today's; the graph's start-up (planner and trajectory server in one
process, until the trajectory server holds the map) against the same with today's map build.
6. big: 100 x 100 x 10 m at 0.1 m (100 M voxels), four seeded cities side by side, crossed
   corner to corner at 5 m: quad-plan's figures and peak RSS (no baseline: today's search state
   alone would take 1.4 GB).

    .venv/bin/python benchmarks/planner.py [--quick]

--quick skips grid100, the big world and the graph start-up. Prints the figures and writes
benchmarks/results/planner.json. Timings are wall times on a shared machine: compare the ratios,
measured in the same run, not the absolute numbers, between runs.
"""
from __future__ import annotations

import argparse
import contextlib
import heapq
import itertools
import json
import math
import os
import pathlib
import platform
import subprocess
import sys
import tempfile
import time
from unittest import mock

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # today's implementation lives in tests/
DEFAULT_WORLD = ROOT / 'config' / 'worlds' / 'default.json'
QUAD_PLAN = pathlib.Path(sys.executable).parent / 'quad-plan'
RESOLUTION_M = 0.1
MARGIN_M = 0.2
FAST_REPEATS = 5       # best of, for the compiled search
SHIPPED_REPEATS = 9    # best of, interleaved with today's search, on the shipped worlds
BASELINE_REPEATS = 3   # best of, for the baseline on the small scenes (once on grid100)
LARGE_REPEATS = 3      # best of, for map builds and searches on the large worlds
COST_TOLERANCE = 1e-9  # relative: equal path costs
SPEEDUP_TARGET = 20.0  # issue 4's requirement on the 100^3 grid
TARGETS = {            # issue 13
    'map_to_edt': 0.1, 'search_to_edt': 0.05, 'expanded_open': 50_000,
    'expanded_city': 200_000, 'quad_plan_peak_rss_mb': 600.0, 'chain_s': 1.0,
    'shipped_to_today': 1.0}  # the search on every shipped world: not slower than today's
WORLDS_DIR = ROOT / 'config' / 'worlds'
SHIPPED_ALGORITHMS = ('astar', 'jps')
LARGE_ALGORITHMS = ('astar', 'jps')


from common import write_results  # noqa: E402
from quad_planner import jump_kernels, search  # noqa: E402
from quad_planner.config import PlannerConfig  # noqa: E402

DEFAULT_ALGORITHM = PlannerConfig().algorithm  # what the chain, pruning and quad-plan run
from quad_planner.pruning import prune  # noqa: E402
from quad_planner.search import plan  # noqa: E402
from quad_world.occupancy import OccupancyMap, resolve_map_settings  # noqa: E402
from quad_world.world import Block, World, load_world  # noqa: E402
from tests.quad_planner import reference_search  # noqa: E402
from tests.quad_world.reference_map import edt_time_s, reference_map  # noqa: E402


# -- scenes ---------------------------------------------------------------------------------------

def block_field(seed: int, size_m: float, count: int, max_width_m: float) -> World:
    """Pillars from the floor and floating slabs, uniformly placed, seeded."""
    rng = np.random.default_rng(seed)
    blocks = []
    for index in range(count):
        low = rng.uniform(0.0, size_m - 0.5, 3)
        width = rng.uniform(0.2, max_width_m, 2)
        if index % 3:  # two thirds are pillars standing on the floor
            low[2] = 0.0
            height = rng.uniform(0.4, 1.0) * size_m
        else:
            height = rng.uniform(0.1, 0.4)
        high = np.minimum(low + [width[0], width[1], height], size_m)
        blocks.append(Block(np.stack([low, high], axis=1).ravel()))
    return World(bounds=[0, size_m, 0, size_m, 0, size_m], blocks=tuple(blocks))


def city_blocks(seed: int, origin=(0.0, 0.0), lots: int = 15, buildings: int = 218,
                size_m: float = 50.0, height_m: float = 10.0, street_m: float = 1.2) -> list:
    """`buildings` of the lots x lots lots of a size_m square (the rest are squares), each a
    box on a random part of its lot (half to all of it per axis), 2 m to height_m tall."""
    rng = np.random.default_rng(seed)
    pitch = size_m / lots
    width = pitch - street_m
    blocks = []
    for lot in sorted(rng.choice(lots * lots, size=buildings, replace=False)):
        i, j = divmod(int(lot), lots)
        footprint = rng.uniform(0.5, 1.0, 2) * width
        offset = rng.uniform(0.0, 1.0, 2) * (width - footprint)
        low = np.array(origin) + np.array([i, j]) * pitch + street_m / 2 + offset
        height = rng.uniform(2.0, height_m)
        blocks.append(Block([low[0], low[0] + footprint[0], low[1], low[1] + footprint[1],
                             0.0, height]))
    return blocks


def city_world(seed: int = 13) -> World:
    """The 50 x 50 x 10 m city of 218 buildings, corner to corner at 5 m (in the streets)."""
    return World(bounds=[0, 50, 0, 50, 0, 10], blocks=tuple(city_blocks(seed)),
                 start=[0.3, 0.3, 5.0], goal=[49.7, 49.7, 5.0], source='<city>')


def open_world(seed: int = 7) -> World:
    """30 x 30 x 10.5 m of open space: a 2 x 2 m column in the middle, eight seeded pillars."""
    rng = np.random.default_rng(seed)
    blocks = [Block([14.0, 16.0, 14.0, 16.0, 0.0, 10.5])]
    for _ in range(8):
        corner = rng.uniform(3.0, 27.0, 2)
        width = rng.uniform(0.3, 1.0, 2)
        blocks.append(Block([corner[0], corner[0] + width[0], corner[1], corner[1] + width[1],
                             0.0, rng.uniform(2.0, 10.5)]))
    return World(bounds=[0, 30, 0, 30, 0, 10.5], blocks=tuple(blocks), start=[1.0, 2.0, 1.5],
                 goal=[29.0, 25.0, 7.0], source='<open>')


def big_world() -> World:
    """100 x 100 x 10 m (100 M voxels at 0.1 m): four cities side by side."""
    blocks = []
    for seed, origin in zip(range(21, 25), itertools.product((0.0, 50.0), repeat=2)):
        blocks += city_blocks(seed, origin)
    return World(bounds=[0, 100, 0, 100, 0, 10], blocks=tuple(blocks), start=[0.3, 0.3, 5.0],
                 goal=[99.7, 99.7, 5.0], source='<big>')


def free_corner(grid: OccupancyMap, corner) -> np.ndarray:
    """The free voxel centre nearest to `corner` [m] (the small scenes' start and goal)."""
    free = np.argwhere(~grid.occupied)
    centres = grid.center_of(free)
    return centres[np.argmin(np.linalg.norm(centres - corner, axis=1))]


def small_scenes(quick: bool):
    dense = block_field(seed=5, size_m=5.0, count=60, max_width_m=0.8)
    yield 'dense5', dense, None, None
    default = load_world(DEFAULT_WORLD)
    yield 'default', default, default.start, default.goal
    if not quick:
        yield 'grid100', block_field(seed=1, size_m=10.0, count=80, max_width_m=1.5), None, None


# -- baselines of the small scenes ----------------------------------------------------------------

def move_box(di: int, dj: int, dk: int) -> tuple:
    """The voxels besides the start the move (di, dj, dk) touches: every corner of the box it
    spans. The search allows no corner cutting, so a move needs all of them free."""
    box = itertools.product(*[(0, d) if d else (0,) for d in (di, dj, dk)])
    return tuple(offset for offset in box if offset != (0, 0, 0))


STEPS = [(di, dj, dk, math.sqrt(di * di + dj * dj + dk * dk), move_box(di, dj, dk))
         for di, dj, dk in itertools.product((-1, 0, 1), repeat=3) if (di, dj, dk) != (0, 0, 0)]


def heapq_astar(occupied: np.ndarray, start: tuple, goal: tuple):
    """A textbook A*: heapq open list, dict costs and parents, a closed set; the same graph as
    the search (26 neighbours, no corner cutting). Returns (cost in voxel edges or None,
    expanded nodes, path)."""
    nx, ny, nz = occupied.shape
    free = (~occupied).ravel().tolist()
    gi, gj, gk = goal
    cost = {start: 0.0}
    parent = {}
    closed = set()
    heap = [(math.dist(start, goal), 0.0, start)]
    expanded = 0
    while heap:
        _, g, node = heapq.heappop(heap)
        if node in closed:
            continue
        closed.add(node)
        expanded += 1
        if node == goal:
            path = [node]
            while path[-1] != start:
                path.append(parent[path[-1]])
            return g, expanded, path[::-1]
        i, j, k = node
        for di, dj, dk, step, box in STEPS:
            a, b, c = i + di, j + dj, k + dk
            if not (0 <= a < nx and 0 <= b < ny and 0 <= c < nz):
                continue
            neighbour = (a, b, c)
            if neighbour in closed or not all(free[((i + oi) * ny + j + oj) * nz + k + ok]
                                              for oi, oj, ok in box):
                continue
            new_cost = g + step
            if new_cost < cost.get(neighbour, math.inf):
                cost[neighbour] = new_cost
                parent[neighbour] = node
                estimate = math.sqrt((a - gi) ** 2 + (b - gj) ** 2 + (c - gk) ** 2)
                heapq.heappush(heap, (new_cost + estimate, new_cost, neighbour))
    return None, expanded, []


def csgraph_dijkstra(grid: OccupancyMap, start_cell, goal_cell):
    """scipy's compiled Dijkstra on the explicit graph of the search (26-connected, no corner
    cutting): (cost [voxel edges], graph build time [s], solve time [s], edges)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import dijkstra
    began = time.perf_counter()
    free = ~grid.occupied
    shape = np.array(grid.shape)
    cells = np.argwhere(free)
    rows, cols, weights = [], [], []
    for di, dj, dk, step, box in STEPS:
        target = cells + (di, dj, dk)
        inside = np.all((target >= 0) & (target < shape), axis=1)
        source, target = cells[inside], target[inside]
        ok = np.ones(len(source), dtype=bool)
        for offset in box:
            ok &= free[tuple((source + offset).T)]
        rows.append(np.ravel_multi_index(tuple(source[ok].T), grid.shape))
        cols.append(np.ravel_multi_index(tuple(target[ok].T), grid.shape))
        weights.append(np.full(int(ok.sum()), step))
    size = int(np.prod(shape))
    graph = coo_matrix((np.concatenate(weights), (np.concatenate(rows), np.concatenate(cols))),
                       shape=(size, size)).tocsr()
    built = time.perf_counter()
    source = np.ravel_multi_index(tuple(start_cell), grid.shape)
    target = np.ravel_multi_index(tuple(goal_cell), grid.shape)
    distances = dijkstra(graph, indices=source, min_only=True)
    solved = time.perf_counter()
    return float(distances[target]), built - began, solved - built, int(graph.nnz)


# -- measurements ---------------------------------------------------------------------------------

def best_of(repeats: int, function):
    times, result = [], None
    for _ in range(repeats):
        began = time.perf_counter()
        result = function()
        times.append(time.perf_counter() - began)
    return min(times), result


def equal_costs(a: float, b: float) -> bool:
    return abs(a - b) <= COST_TOLERANCE * max(abs(a), abs(b))


def measure_small_scene(name, world, start, goal, baseline_repeats):
    map_time, grid = best_of(1, lambda: OccupancyMap.from_world(world, RESOLUTION_M, MARGIN_M))
    if start is None:
        start = free_corner(grid, world.low)
        goal = free_corner(grid, world.high)
    fast = {}
    for algorithm in ('astar', 'jps', 'dijkstra'):
        seconds, result = best_of(FAST_REPEATS, lambda: plan(grid, start, goal, algorithm))
        fast[algorithm] = dict(time_s=seconds, expanded_nodes=result.expanded_nodes,
                               cost_m=result.cost_m, cells=len(result.cells),
                               search_memory_mb=result.search_memory_bytes / 1e6)
    found = plan(grid, start, goal, DEFAULT_ALGORITHM)
    pruning_time, pruned = best_of(FAST_REPEATS, lambda: prune(grid, found.points))
    start_cell = tuple(int(v) for v in grid.index_of(start)[0])
    goal_cell = tuple(int(v) for v in grid.index_of(goal)[0])
    baseline_time, (baseline_cost, baseline_expanded, _) = best_of(
        baseline_repeats, lambda: heapq_astar(grid.occupied, start_cell, goal_cell))
    baseline_cost_m = baseline_cost * grid.resolution
    figures = dict(
        shape=list(grid.shape), voxels=int(grid.occupied.size),
        occupied_fraction=float(grid.occupied.mean()), start=list(map(float, start)),
        goal=list(map(float, goal)), map_time_s=map_time, search=fast,
        baseline=dict(time_s=baseline_time, expanded_nodes=baseline_expanded,
                      cost_m=baseline_cost_m),
        costs_equal=all(equal_costs(fast[a]['cost_m'], baseline_cost_m) for a in fast),
        speedup_astar=baseline_time / fast['astar']['time_s'],
        speedup_dijkstra=baseline_time / fast['dijkstra']['time_s'],
        speedup_jps=baseline_time / fast['jps']['time_s'],
        pruning=dict(time_s=pruning_time, waypoints=len(pruned.waypoints),
                     waypoints_length_m=pruned.length_m, path_length_m=found.length_m))
    if name == 'dense5':
        cost, build, solve, edges = csgraph_dijkstra(grid, start_cell, goal_cell)
        figures['csgraph_dijkstra'] = dict(
            build_time_s=build, solve_time_s=solve, edges=edges,
            cost_m=cost * grid.resolution,
            ratio_to_astar=(build + solve) / fast['astar']['time_s'])
        figures['costs_equal'] &= equal_costs(cost * grid.resolution, baseline_cost_m)
    return figures


def measure_shipped_world(world: World) -> dict:
    """The search from the world's start to its goal, on its map as the planner builds it (the
    world file's resolution and margin): each algorithm against today's search, interleaved
    (one run of each in turn, best of SHIPPED_REPEATS), so that both see the same load."""
    resolution, margin = resolve_map_settings(world)
    grid = OccupancyMap.from_world(world, resolution, margin)
    start_cell, goal_cell = (tuple(int(v) for v in grid.index_of(p)[0])
                             for p in (world.start, world.goal))
    times = {name: [] for name in ('today', *SHIPPED_ALGORITHMS)}
    found = {}
    for _ in range(SHIPPED_REPEATS):
        began = time.perf_counter()
        today = reference_search.search(grid, start_cell, goal_cell)
        times['today'].append(time.perf_counter() - began)
        for algorithm in SHIPPED_ALGORITHMS:
            began = time.perf_counter()
            found[algorithm] = plan(grid, world.start, world.goal, algorithm)
            times[algorithm].append(time.perf_counter() - began)
    _, today_expanded, today_cost, _ = today
    figures = dict(shape=list(grid.shape), voxels=int(grid.occupied.size), resolution_m=resolution,
                   margin_m=margin, today=dict(time_s=min(times['today']),
                                               expanded_nodes=int(today_expanded),
                                               cost_m=today_cost))
    for algorithm, result in found.items():
        figures[algorithm] = dict(
            time_s=min(times[algorithm]), expanded_nodes=result.expanded_nodes,
            cost_m=result.cost_m, path_length_m=result.length_m,
            search_memory_mb=result.search_memory_bytes / 1e6,
            to_today=min(times[algorithm]) / min(times['today']),
            costs_equal=equal_costs(result.cost_m, today_cost))
    return figures


def shipped_worlds():
    for path in sorted(WORLDS_DIR.glob('*.json')):
        yield path.stem, load_world(path)


def search_figures(grid: OccupancyMap, start, goal, algorithm: str, edt: float,
                   today: dict) -> dict:
    """One algorithm's search on `grid` (best of LARGE_REPEATS; jps on the map's index, built
    before) against `today` (time_s, cost_m) and the EDT time `edt`."""
    seconds, found = best_of(LARGE_REPEATS, lambda: plan(grid, start, goal, algorithm))
    return dict(time_s=seconds, expanded_nodes=found.expanded_nodes,
                scanned_cells=found.scanned_cells, cost_m=found.cost_m,
                path_length_m=found.length_m, memory_mb=found.search_memory_bytes / 1e6,
                to_edt=seconds / edt, speedup=today['time_s'] / seconds,
                costs_equal=equal_costs(found.cost_m, today['cost_m']))


def measure_large_world(world: World) -> tuple:
    """Map build, jump index and searches against the EDT and today's implementation:
    (figures, new map)."""
    edt = min(edt_time_s(world, RESOLUTION_M, MARGIN_M) for _ in range(2))
    today_map_time, today_grid = best_of(1, lambda: reference_map(world, RESOLUTION_M,
                                                                  MARGIN_M))
    map_time, grid = best_of(LARGE_REPEATS,
                             lambda: OccupancyMap.from_world(world, RESOLUTION_M, MARGIN_M))
    index_time, index = best_of(LARGE_REPEATS,
                                lambda: jump_kernels.build_index(grid.padded_occupied))
    search.jump_index(grid)
    start_cell, goal_cell = (tuple(int(v) for v in grid.index_of(p)[0])
                             for p in (world.start, world.goal))
    today_time, (_, today_expanded, today_cost, today_memory) = best_of(
        1, lambda: reference_search.search(today_grid, start_cell, goal_cell))
    today = dict(time_s=today_time, expanded_nodes=int(today_expanded), cost_m=today_cost,
                 memory_mb=today_memory / 1e6, to_edt=today_time / edt)
    figures = dict(
        shape=list(grid.shape), voxels=int(grid.occupied.size), blocks=len(world.blocks),
        occupied_fraction=float(grid.occupied.mean()), start=world.start.tolist(),
        goal=world.goal.tolist(), edt_time_s=edt,
        map=dict(time_s=map_time, today_time_s=today_map_time, to_edt=map_time / edt,
                 today_to_edt=today_map_time / edt, speedup=today_map_time / map_time,
                 equal_to_today=bool(np.array_equal(grid.occupied, today_grid.occupied)),
                 memory_mb=grid.padded_occupied.nbytes / 1e6),
        jump_index=dict(time_s=index_time, to_edt=index_time / edt,
                        map_and_index_to_edt=(map_time + index_time) / edt,
                        memory_mb=index[0].nbytes / 1e6),
        search=dict(today=today, **{algorithm: search_figures(
            grid, world.start, world.goal, algorithm, edt, today)
            for algorithm in LARGE_ALGORITHMS}))
    return figures, grid


def planning_chain(world: World) -> dict:
    """Map (and, for jps, its jump index), search with the planner's default algorithm,
    pruning and the trajectory (min-snap, time optimisation, repair and feasibility, as the
    trajectory server runs them with config/trajectory.yaml) on `world`."""
    from quad_config.files import load_config
    from quad_model.vehicle import load_vehicle
    from quad_trajectory import builder
    from quad_trajectory.config import TrajectoryConfig
    config = load_config(TrajectoryConfig, ROOT / 'config' / 'trajectory.yaml', 'quad_trajectory')
    vehicle = load_vehicle(config.vehicle)
    builder.warm_up(config, with_collision_check=True)
    runs = []
    for _ in range(LARGE_REPEATS):
        began = time.perf_counter()
        grid = OccupancyMap.from_world(world, RESOLUTION_M, MARGIN_M)
        if DEFAULT_ALGORITHM == 'jps':
            search.jump_index(grid)
        mapped = time.perf_counter()
        found = plan(grid, world.start, world.goal, DEFAULT_ALGORITHM)
        pruned = prune(grid, found.points)
        pruned_at = time.perf_counter()
        trajectory = builder.build_trajectory(pruned.waypoints, config, grid, vehicle)
        ended = time.perf_counter()
        runs.append(dict(algorithm=DEFAULT_ALGORITHM, total_s=ended - began,
                         map_s=mapped - began, search_s=found.time_s,
                         pruning_s=pruned.time_s, trajectory_s=ended - pruned_at,
                         min_snap_s=trajectory.min_snap_time_s,
                         time_optimization_s=trajectory.time_optimization_time_s,
                         repair_s=trajectory.repair_time_s,
                         feasibility_s=trajectory.feasibility_time_s,
                         waypoints=len(pruned.waypoints), repair_rounds=trajectory.repair_rounds,
                         duration_s=float(trajectory.segment_durations.sum())))
    return min(runs, key=lambda run: run['total_s'])


def incremental_update(world: World, grid: OccupancyMap, added: Block) -> dict:
    """The map after removing the block nearest the centre of `world` and adding `added`:
    OccupancyMap.updated against a full rebuild, now and as today's implementation built it, and
    the jump index carried along (jump_kernels.updated_index) against building it again (best of
    LARGE_REPEATS, today's once)."""
    centre = world.bounds.reshape(3, 2).mean(axis=1)
    removed = min(world.blocks, key=lambda b: np.linalg.norm((b.low + b.high) / 2 - centre))
    blocks = tuple(b for b in world.blocks if b is not removed) + (added,)
    after = World(bounds=world.bounds, blocks=blocks)
    update_time, updated = best_of(LARGE_REPEATS, lambda: grid.updated(after, [removed, added]))
    rebuild_time, rebuilt = best_of(
        LARGE_REPEATS, lambda: OccupancyMap.from_world(after, RESOLUTION_M, MARGIN_M))
    today_time, _ = best_of(1, lambda: reference_map(after, RESOLUTION_M, MARGIN_M))
    regions = grid.update_regions([removed, added])
    copy_time, _ = best_of(LARGE_REPEATS, lambda: grid.padded_occupied.copy())
    index = search.jump_index(grid)
    index_update_time, carried = best_of(LARGE_REPEATS, lambda: jump_kernels.updated_index(
        index, updated.padded_occupied, regions))
    index_build_time, built = best_of(LARGE_REPEATS,
                                      lambda: jump_kernels.build_index(updated.padded_occupied))
    return dict(update_s=update_time, rebuild_s=rebuild_time, speedup=rebuild_time / update_time,
                today_rebuild_s=today_time, speedup_to_today=today_time / update_time,
                grid_copy_s=copy_time,
                region_voxels=int(sum(np.prod(last - first + 1) for first, last in regions)),
                equal=bool(np.array_equal(updated.occupied, rebuilt.occupied)),
                index_update_s=index_update_time, index_build_s=index_build_time,
                index_equal=bool(np.array_equal(carried[0], built[0])))


def over_the_roofs(world: World, grid: OccupancyMap, height_m: float, edt: float) -> dict:
    """The city crossed corner to corner at `height_m` instead, each algorithm against today's
    search."""
    start, goal = (np.array([*world.start[:2], height_m]), np.array([*world.goal[:2], height_m]))
    start_cell, goal_cell = (tuple(int(v) for v in grid.index_of(p)[0]) for p in (start, goal))
    today_time, (_, today_expanded, today_cost, _) = best_of(
        1, lambda: reference_search.search(grid, start_cell, goal_cell))
    today = dict(time_s=today_time, expanded_nodes=int(today_expanded), cost_m=today_cost)
    return dict(height_m=height_m, octile_m=float(np.linalg.norm(goal - start)), today=today,
                **{algorithm: search_figures(grid, start, goal, algorithm, edt, today)
                   for algorithm in LARGE_ALGORITHMS})


TODAYS_QUAD_PLAN = '''
import json, sys
sys.path.insert(0, sys.argv[1])
from quad_planner import kernels
from quad_planner.pruning import prune
from quad_world.world import load_world
from tests.quad_planner import reference_search
from tests.quad_world.reference_map import reference_map
kernels.warm_up()
world = load_world(sys.argv[2])
grid = reference_map(world, 0.1, 0.2)
start, goal = (tuple(int(v) for v in grid.index_of(p)[0]) for p in (world.start, world.goal))
cells, expanded, cost, _ = reference_search.search(grid, start, goal)
waypoints = prune(grid, grid.center_of(cells)).waypoints
print(json.dumps({'expanded_nodes': int(expanded), 'waypoints': waypoints.tolist()}))
'''


# A small launcher: a child forked from this (large) benchmark process would inherit its resident
# pages' high-water mark (ru_maxrss counts the memory before exec); the launcher's children fork
# from a fresh interpreter.
LAUNCHER = '''
import json, os, subprocess, sys
with open(sys.argv[1], 'w') as output:
    process = subprocess.Popen(sys.argv[2:], stdout=output, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(process.pid, 0)
print(json.dumps({'code': os.waitstatus_to_exitcode(status), 'peak_rss_kb': usage.ru_maxrss,
                  'stderr': process.stderr.read().decode()[-2000:]}))
'''


def peak_rss_mb(command: list) -> tuple:
    """(peak resident set size [MB] of the process `command` starts, its stdout)."""
    with tempfile.TemporaryDirectory() as directory:
        path = pathlib.Path(directory) / 'stdout'
        done = subprocess.run([sys.executable, '-c', LAUNCHER, str(path), *command],
                              capture_output=True, text=True, check=True, timeout=1800)
        result = json.loads(done.stdout)
        if result['code'] != 0:
            raise RuntimeError(f'{command[0]} failed: {result["stderr"]}')
        return result['peak_rss_kb'] / 1024, path.read_text()


def quad_plan_memory(world: World, with_today: bool) -> dict:
    """Peak RSS of quad-plan on `world` (written to a temporary world file), and with
    `with_today` of a process that runs today's map and search the same way."""
    with tempfile.TemporaryDirectory() as directory:
        path = pathlib.Path(directory) / 'world.json'
        path.write_text(json.dumps(world.to_dict()))
        began = time.perf_counter()
        rss, output = peak_rss_mb([str(QUAD_PLAN), str(path)])
        figures = dict(peak_rss_mb=rss, wall_s=time.perf_counter() - began)
        document = json.loads(output)
        figures.update({key: document[key] for key in (
            'algorithm', 'expanded_nodes', 'scanned_cells', 'map_time_s', 'index_time_s',
            'search_time_s', 'pruning_time_s', 'length_m')})
        figures['waypoints'] = len(document['waypoints'])
        if with_today:
            began = time.perf_counter()
            rss, _ = peak_rss_mb([sys.executable, '-c', TODAYS_QUAD_PLAN, str(ROOT), str(path)])
            figures.update(today_peak_rss_mb=rss, today_wall_s=time.perf_counter() - began)
    return figures


class _TodaysMap:
    """OccupancyMap.from_world as it was: what the planner node builds in the baseline."""

    from_world = staticmethod(reference_map)


def graph_startup_s(world_file: pathlib.Path, today: bool) -> float:
    """[s] wall time from creating the planner node to the trajectory server holding the map
    (both in this process, on a private context), with today's map build when `today`."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter

    from quad_planner.node import PlannerNode
    from quad_trajectory.node import TrajectoryNode
    context = rclpy.Context()
    rclpy.init(context=context)
    patch = mock.patch('quad_planner.planner.OccupancyMap', _TodaysMap) if today \
        else contextlib.nullcontext()
    executor = SingleThreadedExecutor(context=context)
    nodes = []
    try:
        with patch:
            began = time.perf_counter()
            nodes.append(PlannerNode(context=context, parameter_overrides=[
                Parameter('world_file', value=str(world_file))]))
            nodes.append(TrajectoryNode(context=context))
            for node in nodes:
                executor.add_node(node)
            while nodes[1].occupancy_map is None:
                if time.perf_counter() - began > 120:
                    raise RuntimeError('the trajectory server got no map within 120 s')
                executor.spin_once(timeout_sec=0.01)
            return time.perf_counter() - began
    finally:
        for node in nodes:
            executor.remove_node(node)
            node.destroy_node()
        executor.shutdown()
        rclpy.try_shutdown(context=context)


def graph_startup(world: World) -> dict:
    with tempfile.TemporaryDirectory() as directory:
        path = pathlib.Path(directory) / 'world.json'
        path.write_text(json.dumps(world.to_dict()))
        today = graph_startup_s(path, today=True)
        new = min(graph_startup_s(path, today=False) for _ in range(2))
    return dict(startup_s=new, today_startup_s=today, speedup=today / new)


COLD_COMPILE = '''
import time
began = time.perf_counter()
from quad_planner import search
imported = time.perf_counter()
compile_s = search.warm_up()
print(imported - began, compile_s)
'''


def compile_times():
    """(cold compile [s] with an empty numba cache, warm load [s] from the project's cache)."""
    search.warm_up()  # make sure the project's cache is filled
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        output = subprocess.run([sys.executable, '-c', COLD_COMPILE], env=env, check=True,
                                capture_output=True, text=True, timeout=600).stdout.split()
    warm = subprocess.run([sys.executable, '-c', COLD_COMPILE], check=True,
                          capture_output=True, text=True, timeout=600).stdout.split()
    return float(output[1]), float(warm[1]), float(warm[0])


# -- report ---------------------------------------------------------------------------------------

def ms(seconds: float) -> str:
    return f'{1e3 * seconds:.1f} ms'


def report_small(name, figures):
    search, baseline = figures['search'], figures['baseline']
    print(f'\n{name}: {"x".join(map(str, figures["shape"]))} voxels, '
          f'{100 * figures["occupied_fraction"]:.1f}% occupied, map built in '
          f'{ms(figures["map_time_s"])}')
    print(f'  {"search":<22}{"time [ms]":>12}{"expanded":>12}{"cost [m]":>14}')
    for label, row in (('A* (numba)', search['astar']), ('jps (numba)', search['jps']),
                       ('Dijkstra (numba)', search['dijkstra']),
                       ('A* (heapq baseline)', baseline)):
        print(f'  {label:<22}{1e3 * row["time_s"]:>12.2f}{row["expanded_nodes"]:>12}'
              f'{row["cost_m"]:>14.6f}')
    print(f'  speed-up vs baseline: A* {figures["speedup_astar"]:.1f}x, jps '
          f'{figures["speedup_jps"]:.1f}x, Dijkstra {figures["speedup_dijkstra"]:.1f}x; equal '
          f'costs: {figures["costs_equal"]}')
    pruning = figures['pruning']
    print(f'  line-of-sight pruning: {1e3 * pruning["time_s"]:.3f} ms, '
          f'{search["astar"]["cells"]} cells -> {pruning["waypoints"]} waypoints, '
          f'{pruning["path_length_m"]:.3f} m -> {pruning["waypoints_length_m"]:.3f} m')
    if 'csgraph_dijkstra' in figures:
        cs = figures['csgraph_dijkstra']
        print(f'  scipy csgraph Dijkstra: graph {ms(cs["build_time_s"])} ({cs["edges"]} edges) '
              f'+ solve {ms(cs["solve_time_s"])} = {cs["ratio_to_astar"]:.1f}x the numba A*; '
              f'cost {cs["cost_m"]:.6f} m')


def report_shipped(results: dict) -> None:
    print(f'\nshipped worlds (config/worlds/, start to goal, the world\'s resolution and margin; '
          f'best of {SHIPPED_REPEATS}, interleaved with today\'s search):')
    print(f'  {"world":<9}{"voxels":>10}  {"search":<10}{"time [ms]":>10}{"expanded":>10}'
          f'{"/ today":>9}{"cost [m]":>12}  equal')
    for name, figures in results.items():
        today = figures['today']
        print(f'  {name:<9}{figures["voxels"]:>10}  {"today":<10}{1e3 * today["time_s"]:>10.2f}'
              f'{today["expanded_nodes"]:>10}{"":>9}{today["cost_m"]:>12.6f}')
        for algorithm in SHIPPED_ALGORITHMS:
            row = figures[algorithm]
            print(f'  {"":<9}{"":>10}  {algorithm:<10}{1e3 * row["time_s"]:>10.2f}'
                  f'{row["expanded_nodes"]:>10}{row["to_today"]:>8.2f}x{row["cost_m"]:>12.6f}  '
                  f'{row["costs_equal"]}')


def report_search(label: str, row: dict, today: dict) -> None:
    scanned = f', {row["scanned_cells"]} cells scanned' if row['scanned_cells'] else ''
    print(f'  {label}: {ms(row["time_s"])} = {row["to_edt"]:.4f}x the EDT, '
          f'{row["expanded_nodes"]} expanded{scanned}, {row["memory_mb"]:.1f} MB; '
          f'{row["speedup"]:.1f}x today\'s speed; cost {row["cost_m"]:.6f} m, equal to '
          f'today\'s: {row["costs_equal"]}')


def report_large(name, figures):
    m, index, s = figures['map'], figures['jump_index'], figures['search']
    today = s['today']
    print(f'\n{name}: {"x".join(map(str, figures["shape"]))} = {figures["voxels"] / 1e6:.2f} M '
          f'voxels, {figures["blocks"]} blocks, {100 * figures["occupied_fraction"]:.1f}% '
          f'occupied; scipy EDT of the grid {figures["edt_time_s"]:.3f} s')
    print(f'  map: {ms(m["time_s"])} = {m["to_edt"]:.4f}x the EDT (today {m["today_time_s"]:.3f}'
          f' s = {m["today_to_edt"]:.2f}x; {m["speedup"]:.0f}x faster), {m["memory_mb"]:.1f} MB, '
          f'equal to today\'s: {m["equal_to_today"]}')
    print(f'  jump index: {ms(index["time_s"])} = {index["to_edt"]:.4f}x the EDT (map and index '
          f'{index["map_and_index_to_edt"]:.4f}x), {index["memory_mb"]:.1f} MB')
    print(f'  today\'s A*: {today["time_s"]:.3f} s = {today["to_edt"]:.3f}x the EDT, '
          f'{today["expanded_nodes"]} expanded, {today["memory_mb"]:.0f} MB')
    for algorithm in LARGE_ALGORITHMS:
        report_search(algorithm, s[algorithm], today)


def report_city_extras(figures):
    chain = figures['chain']
    index = 'and jump index ' if chain['algorithm'] == 'jps' else ''
    print(f'  planning chain ({chain["algorithm"]}) {ms(chain["total_s"])}: map '
          f'{index}{ms(chain["map_s"])}, search '
          f'{ms(chain["search_s"])}, pruning {ms(chain["pruning_s"])}, trajectory '
          f'{ms(chain["trajectory_s"])} (min-snap {ms(chain["min_snap_s"])}, time optimisation '
          f'{ms(chain["time_optimization_s"])}, repair {ms(chain["repair_s"])}, feasibility '
          f'{ms(chain["feasibility_s"])}); {chain["waypoints"]} waypoints')
    memory = figures['quad_plan']
    print(f'  quad-plan ({memory["algorithm"]}): peak RSS {memory["peak_rss_mb"]:.0f} MB in '
          f'{memory["wall_s"]:.2f} s '
          f'(today\'s map and search: {memory["today_peak_rss_mb"]:.0f} MB in '
          f'{memory["today_wall_s"]:.2f} s)')
    roofs = figures['over_the_roofs']
    print(f'  at {roofs["height_m"]:g} m instead (a straight {roofs["octile_m"]:.3f} m): today '
          f'{roofs["today"]["time_s"]:.3f} s, {roofs["today"]["expanded_nodes"]} expanded')
    for algorithm in LARGE_ALGORITHMS:
        report_search(f'  {algorithm}', roofs[algorithm], roofs['today'])
    report_update('city', figures['update'])
    if 'startup' in figures:
        startup = figures['startup']
        print(f'  graph start-up (planner + trajectory server, until the map is shared): '
              f'{startup["startup_s"]:.3f} s vs today\'s {startup["today_startup_s"]:.3f} s '
              f'({startup["speedup"]:.1f}x)')


def report_update(name: str, update: dict) -> None:
    print(f'  {name}: incremental update {ms(update["update_s"])} ({update["region_voxels"]} '
          f'voxels looked at; copying the grid alone {ms(update["grid_copy_s"])}) vs full '
          f'rebuild {ms(update["rebuild_s"])} ({update["speedup"]:.1f}x) and today\'s '
          f'{ms(update["today_rebuild_s"])} ({update["speedup_to_today"]:.0f}x); equal: '
          f'{update["equal"]}')
    print(f'  {name}: jump index carried along {ms(update["index_update_s"])} vs built again '
          f'{ms(update["index_build_s"])}; equal: {update["index_equal"]}')


def planner_ratios(results: dict) -> dict:
    """The compiled A* over the textbook one per small scene, and each issue-13 figure that is
    a time over a same-run baseline (scipy's EDT, today's implementation) inverted: baseline
    over ours (higher is better)."""
    ratios = {f'{name}: speedup of A* over textbook': figures['speedup_astar']
              for name, figures in results['scenes'].items()}
    for row in results['target_checks']:
        if row['target'].endswith(('/ EDT', "/ today's")) and row['value'] > 0:
            ratios[f'{row["target"]} (inverted)'] = 1.0 / row['value']
    return ratios


def check_targets(results: dict) -> list:
    """Each issue-13 target: (name, value, limit, met)."""
    large = results['large']
    rows = []
    for name in ('open', 'city'):
        rows.append((f'{name}: map / EDT', large[name]['map']['to_edt'], TARGETS['map_to_edt']))
        rows.append((f'{name}: map and jump index / EDT',
                     large[name]['jump_index']['map_and_index_to_edt'], TARGETS['map_to_edt']))
        for algorithm in LARGE_ALGORITHMS:
            found = large[name]['search'][algorithm]
            rows.append((f'{name}: {algorithm} search / EDT', found['to_edt'],
                         TARGETS['search_to_edt']))
            rows.append((f'{name}: {algorithm} expanded nodes', found['expanded_nodes'],
                         TARGETS[f'expanded_{name}']))
    rows.append(('city: quad-plan peak RSS [MB]', large['city']['quad_plan']['peak_rss_mb'],
                 TARGETS['quad_plan_peak_rss_mb']))
    rows.append(('city: planning chain [s]', large['city']['chain']['total_s'],
                 TARGETS['chain_s']))
    for name, figures in results['shipped'].items():
        for algorithm in SHIPPED_ALGORITHMS:
            rows.append((f'{name}: {algorithm} / today\'s', figures[algorithm]['to_today'],
                         TARGETS['shipped_to_today']))
    return [dict(target=name, value=value, limit=limit, met=bool(value <= limit))
            for name, value, limit in rows]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--quick', action='store_true',
                        help='skip the 100^3 scene, the 100 M-voxel world and the start-up')
    args = parser.parse_args(argv)
    cold, warm, import_s = compile_times()
    print(f'kernels: cold compile {cold:.2f} s, load from cache {warm:.3f} s '
          f'(import {import_s:.2f} s)')
    results = dict(machine=platform.platform(), python=platform.python_version(),
                   compile=dict(cold_s=cold, cached_s=warm, import_s=import_s), scenes={},
                   large={}, targets=TARGETS, shipped={})
    for name, world in shipped_worlds():
        results['shipped'][name] = measure_shipped_world(world)
    report_shipped(results['shipped'])
    for name, world, start, goal in small_scenes(args.quick):
        repeats = 1 if name == 'grid100' else BASELINE_REPEATS
        results['scenes'][name] = measure_small_scene(name, world, start, goal, repeats)
        report_small(name, results['scenes'][name])
    default = load_world(DEFAULT_WORLD)
    results['default_update'] = incremental_update(
        default, OccupancyMap.from_world(default, RESOLUTION_M, MARGIN_M),
        Block([2.0, 2.4, 3.0, 3.4, 0.0, 1.5], name='added'))
    print('\nmap updates (a block removed, one added):')
    report_update('default', results['default_update'])
    for name, make in (('open', open_world), ('city', city_world)):
        world = make()
        figures, grid = measure_large_world(world)
        results['large'][name] = figures
        report_large(name, figures)
        if name == 'city':
            figures['chain'] = planning_chain(world)
            figures['quad_plan'] = quad_plan_memory(world, with_today=True)
            figures['over_the_roofs'] = over_the_roofs(world, grid, 8.0, figures['edt_time_s'])
            figures['update'] = incremental_update(
                world, grid, Block([24.0, 26.0, 30.0, 32.0, 0.0, 3.0], name='added'))
            if not args.quick:
                figures['startup'] = graph_startup(world)
            report_city_extras(figures)
        del grid
    if not args.quick:
        world = big_world()
        big = quad_plan_memory(world, with_today=False)
        big.update(voxels=int(np.prod(np.round((world.high - world.low) / RESOLUTION_M))),
                   blocks=len(world.blocks))
        results['large']['big'] = big
        print(f'\nbig: {big["voxels"] / 1e6:.0f} M voxels, {big["blocks"]} blocks: quad-plan '
              f'({big["algorithm"]}) peak RSS {big["peak_rss_mb"]:.0f} MB, map '
              f'{big["map_time_s"]:.3f} s, jump index {big["index_time_s"]:.3f} s, search '
              f'{big["search_time_s"]:.3f} s ({big["expanded_nodes"]} expanded, '
              f'{big["scanned_cells"]} cells scanned), pruning {ms(big["pruning_time_s"])}, '
              f'{big["wall_s"]:.1f} s in all')
    results['target_checks'] = check_targets(results)
    print('\nissue 13 targets:')
    for row in results['target_checks']:
        print(f'  {row["target"]:<34}{row["value"]:>14.4g} <= {row["limit"]:<10g}'
              f'{"met" if row["met"] else "NOT MET"}')
    print()
    write_results('planner', results, planner_ratios)
    failures = [name for name, f in results['scenes'].items() if not f['costs_equal']]
    failures += [f'{name} ({algorithm}): costs differ from today\'s'
                 for name, f in results['large'].items() if 'search' in f
                 for algorithm in LARGE_ALGORITHMS if not f['search'][algorithm]['costs_equal']]
    failures += [f'{name} ({algorithm}): costs differ from today\'s'
                 for name, f in results['shipped'].items() for algorithm in SHIPPED_ALGORITHMS
                 if not f[algorithm]['costs_equal']]
    failures += [f'city over the roofs ({algorithm}): costs differ from today\'s'
                 for algorithm in LARGE_ALGORITHMS
                 if not results['large']['city']['over_the_roofs'][algorithm]['costs_equal']]
    failures += [f'{name}: map differs from today\'s' for name, f in results['large'].items()
                 if 'map' in f and not f['map']['equal_to_today']]
    if not (results['large']['city']['update']['equal'] and results['default_update']['equal']):
        failures.append('the updated map differs from a rebuild')
    if not (results['large']['city']['update']['index_equal'] and
            results['default_update']['index_equal']):
        failures.append('the carried jump index differs from a new one')
    if 'grid100' in results['scenes'] and \
            results['scenes']['grid100']['speedup_astar'] < SPEEDUP_TARGET:
        failures.append(f'grid100 speed-up below {SPEEDUP_TARGET:g}x')
    if failures:
        print(f'FAILED: {", ".join(failures)}', file=sys.stderr)
        return 1
    return 0


if __name__ == '__main__':
    sys.exit(main())
