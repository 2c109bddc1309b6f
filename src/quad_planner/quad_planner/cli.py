"""quad-plan: plan a path through a world file from the command line (no ROS).

    quad-plan WORLD.json [--start X Y Z] [--goal X Y Z] [--resolution R] [--margin M]
              [--algorithm jps|astar|dijkstra] [--pruning line-of-sight|every-third|none]
              [--output FILE]

Prints one JSON object (and writes it to FILE with --output): the full grid path and the pruned
waypoints [m], their lengths, the expanded nodes (jps: jump points, and the cells its scans
passed), the search's memory and the timings (index_time_s: building the map's jump index, jps
only). Start, goal, resolution and margin default to the world file's (then 0.1 m and 0.2 m). Any
error: exit code 2 and one line on stderr.
"""
import argparse
import json
import sys

from quad_common.cli import ArgumentParser, UsageError, bad_input
from quad_planner.config import PlannerConfig
from quad_planner.errors import PlanningError
from quad_planner.planner import Planner
from quad_planner.pruning import PRUNING_METHODS
from quad_planner.search import ALGORITHMS
from quad_world.occupancy import OccupancyMapError
from quad_world.world import WorldFileError, load_world

PROGRAM = 'quad-plan'
DECIMALS = 9
"""Coordinates are printed to the nanometre: voxel centres such as 0.1 * 11.5 print as 1.15."""


def _parser() -> argparse.ArgumentParser:
    parser = ArgumentParser(
        prog=PROGRAM, description='Plan a collision-free path through a world file (A*, jump '
        'point search or Dijkstra on the inflated voxel grid, then waypoint pruning) and print '
        'it as JSON.')
    parser.add_argument('world', metavar='WORLD.json', help='world file (MEAM 620 format)')
    parser.add_argument('--start', nargs=3, type=float, metavar=('X', 'Y', 'Z'),
                        help="[m] start position (default: the world file's)")
    parser.add_argument('--goal', nargs=3, type=float, metavar=('X', 'Y', 'Z'),
                        help="[m] goal position (default: the world file's)")
    parser.add_argument('--resolution', type=float, metavar='R',
                        help="[m] voxel edge (default: the world file's, else 0.1)")
    parser.add_argument('--margin', type=float, metavar='M',
                        help="[m] obstacle inflation (default: the world file's, else 0.2)")
    parser.add_argument('--algorithm', choices=ALGORITHMS, default=PlannerConfig.algorithm)
    parser.add_argument('--pruning', choices=PRUNING_METHODS, default='line-of-sight')
    parser.add_argument('--output', metavar='FILE', help='also write the JSON to FILE')
    return parser


def _endpoint(world, name: str, given):
    if given is not None:
        return given
    value = getattr(world, name)
    if value is None:
        raise UsageError(f'{world.source} has no "{name}"; give --{name} X Y Z')
    return value.tolist()


def result_document(result, compile_time_s: float, index_time_s: float = 0.0) -> dict:
    """The JSON object quad-plan prints for a PlanResult (`index_time_s`: the jump index built
    with the map, besides any the request built)."""
    return {
        'path': result.path.round(DECIMALS).tolist(),
        'waypoints': result.waypoints.round(DECIMALS).tolist(),
        'length_m': result.path_length_m,
        'waypoints_length_m': result.waypoints_length_m,
        'expanded_nodes': result.expanded_nodes,
        'scanned_cells': result.scanned_cells,
        'search_memory_bytes': result.search_memory_bytes,
        'planning_time_s': result.planning_time_s,
        'search_time_s': result.search_time_s,
        'pruning_time_s': result.pruning_time_s,
        'map_time_s': result.map_time_s,
        'index_time_s': index_time_s + result.index_time_s,
        'compile_time_s': compile_time_s,
        'start': result.start.tolist(),
        'goal': result.goal.tolist(),
        'algorithm': result.algorithm,
        'pruning': result.pruning,
    }


def run(argv) -> dict:
    """Parse `argv`, plan, write --output; the printed document, or UsageError/ValueError."""
    args = _parser().parse_args(argv)
    world = load_world(args.world)
    start, goal = _endpoint(world, 'start', args.start), _endpoint(world, 'goal', args.goal)
    planner = Planner(world, args.resolution, args.margin, args.algorithm, args.pruning)
    document = result_document(planner.plan(start, goal), planner.compile_time_s,
                               planner.index_time_s)
    if args.output:
        try:
            with open(args.output, 'w') as stream:
                json.dump(document, stream)
                stream.write('\n')
        except OSError as error:
            raise UsageError(f'cannot write {args.output}: {error.strerror}') from None
    return document


def main(argv=None) -> int:
    try:
        document = run(sys.argv[1:] if argv is None else argv)
    except (UsageError, WorldFileError, OccupancyMapError, PlanningError) as error:
        return bad_input(PROGRAM, error)
    print(json.dumps(document))
    return 0


if __name__ == '__main__':
    sys.exit(main())
