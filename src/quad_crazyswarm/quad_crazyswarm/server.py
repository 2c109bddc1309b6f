"""`quad-fly --crazyswarm2 [crazyflies.yaml]`: serve a simulated swarm as Crazyswarm2's
crazyflie_server until Ctrl-C (quad_crazyswarm.node), optionally recording every topic.

The recorder is handed in by the caller (quad-fly's, a class taking the node and the bag
path, with close() and counts()), so that this package needs nothing of the bring-up's.
"""
from __future__ import annotations

import pathlib
import sys

from quad_common.node_main import run_node
from quad_config.paths import config_file
from quad_crazyswarm.config import CrazyfliesError, load_swarm

DEFAULT_CRAZYFLIES = 'crazyflies.yaml'  # config/crazyflies.yaml


def default_crazyflies() -> pathlib.Path:
    return config_file(DEFAULT_CRAZYFLIES)


def serve(crazyflies, out_dir, recorder_class=None, realtime_factor=None,
          program: str = 'quad-fly') -> int:
    """Serve until SIGINT/SIGTERM; the exit code (2 for a bad crazyflies.yaml or bag path)."""
    from quad_crazyswarm.node import CrazyflieServerNode
    try:
        swarm = load_swarm(crazyflies)
    except CrazyfliesError as error:
        print(f'{program}: {error}', file=sys.stderr)
        return 2
    factor = 1.0 if realtime_factor is None else realtime_factor
    recorder = None
    if recorder_class is not None:
        bag = pathlib.Path(out_dir) / 'bag'
        if bag.exists():
            print(f'{program}: {bag} already exists: a bag is never overwritten',
                  file=sys.stderr)
            return 2
        recorder = lambda node: recorder_class(node, bag)  # noqa: E731
        print(f'{program}: recording into {bag}', flush=True)
    print(f'{program}: Crazyswarm2 server for {", ".join(r.name for r in swarm.robots)} '
          f'({crazyflies}); Ctrl-C to stop', flush=True)
    return run_node(lambda: CrazyflieServerNode(swarm, factor, recorder), [program],
                    startup_errors=(ValueError,))
