"""Crazyswarm2's own example scripts, unchanged, against `quad-fly --crazyswarm2`.

They run as subprocesses with PYTHONPATH at the pinned crazyflie_py (shared/peers above, or
$QUADFLIGHT_PEERS), on this test's private ROS domain with localhost discovery. The server runs
in this process (quad_crazyswarm.node, on a Context of its own), so that its vehicles' history
and the commands it carried out can be checked: hello_world.py (take off, hover, land),
figure8.py (the uploaded figure-8 CSV flown by both vehicles), swap.py (two vehicles swap
places by go_to) and cmd_full_state.py (the figure-8 streamed); and hello_world.py once through
the command itself, with --record, from its bag. The examples sleep in real time: about 10 s
(hello_world), 19 s (figure8), 19 s (swap) and 12 s (cmd_full_state).
"""
import os
import pathlib
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

from quad_config.paths import config_file
from quad_crazyflie.commander import SetpointSource
from quad_crazyswarm.config import load_swarm

pytestmark = [pytest.mark.graph, pytest.mark.wall_clock]  # the server flies in real time

REPOSITORY = pathlib.Path(__file__).resolve().parents[2]
# [s] the longest an example may take (its sleeps, rclpy's start-up and discovery, on a loaded
# machine).
EXAMPLE_TIMEOUT_S = 180
# [m] how far the vehicle may be from the CSV's trajectory (shifted to the hover point): the
# controller's tracking error on the figure-8 (up to 1.2 m/s), with the crazyflie preset's
# 72 ms motor lag and the commander's setpoint held over 10 ms (100 Hz: up to 9.7 mm from the
# trajectory at that speed), measured 5.1 mm (2026-12-18, both vehicles); allowed three times
# that. The commander's float32 evaluation adds ~1e-6 m.
TRAJECTORY_TRACKING_M = 0.015
# [m] a vehicle at rest at a go_to's goal or a hover point, 0.3 s after the plan ended.
AT_REST_M = 0.01


def peers_folder():
    """The pinned peers' folder: $QUADFLIGHT_PEERS, else a shared/peers above the checkout."""
    if os.environ.get('QUADFLIGHT_PEERS'):
        return pathlib.Path(os.environ['QUADFLIGHT_PEERS'])
    for parent in REPOSITORY.parents:
        if (parent / 'shared' / 'peers').is_dir():
            return parent / 'shared' / 'peers'
    return None


PEERS = peers_folder()
CRAZYFLIE_PY = PEERS / 'crazyswarm2' / 'crazyflie_py' if PEERS else None
EXAMPLES = PEERS / 'crazyswarm2' / 'crazyflie_examples' / 'crazyflie_examples' if PEERS else None
needs_peers = pytest.mark.skipif(
    CRAZYFLIE_PY is None or not (CRAZYFLIE_PY / 'crazyflie_py').is_dir(),
    reason='no pinned crazyflie_py: neither $QUADFLIGHT_PEERS nor a shared/peers folder above '
           'the checkout (the Crazyswarm2 examples are not the project\'s code)')


def example_environment() -> dict:
    env = dict(os.environ)
    env['PYTHONPATH'] = os.pathsep.join([str(CRAZYFLIE_PY), env.get('PYTHONPATH', '')])
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    return env


def run_example(name: str) -> subprocess.CompletedProcess:
    done = subprocess.run([sys.executable, str(EXAMPLES / name)], env=example_environment(),
                          capture_output=True, text=True, timeout=EXAMPLE_TIMEOUT_S,
                          cwd=str(EXAMPLES))
    assert done.returncode == 0, f'{name} failed:\n{done.stdout[-2000:]}\n{done.stderr[-4000:]}'
    return done


class ServerInProcess:
    """The crazyflie_server node on a Context of its own, spun in a thread."""

    def __init__(self, crazyflies):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor

        from quad_crazyswarm.node import CrazyflieServerNode
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=int(os.environ['ROS_DOMAIN_ID']))
        self.node = CrazyflieServerNode(load_swarm(crazyflies), context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.thread.start()

    def _spin(self):
        while not self.stop.is_set() and self.context.ok():
            self.executor.spin_once(timeout_sec=0.05)

    def finish(self, wait_s=3.0):
        """Stop stepping once every vehicle is on the ground (or after `wait_s` [s]:
        hello_world.py's last sleep ends as its landing does, and the vehicle then drops its
        last 4 cm), so that the history can be read."""
        deadline = time.monotonic() + wait_s
        vehicles = self.node.swarm.vehicles.values()
        while time.monotonic() < deadline and not all(v.simulator.on_ground for v in vehicles):
            time.sleep(0.05)
        self.stop.set()
        self.thread.join(timeout=10)
        return self.node

    def close(self):
        self.stop.set()
        self.thread.join(timeout=10)
        self.executor.shutdown()
        self.node.destroy_node()
        self.context.try_shutdown()


@pytest.fixture
def server():
    running = ServerInProcess(config_file('crazyflies.yaml'))
    yield running
    running.close()


def run_on(server, example: str):
    """Run the example against the server, then stop the server: its node."""
    run_example(example)
    return server.finish()


def commands(node, service, name=None):
    return [(t, n, request) for t, n, s, request in node.commands
            if s == service and (name is None or n == name)]


def position_at(vehicle, time_s) -> np.ndarray:
    sample = min(vehicle.history, key=lambda s: abs(s.time_s - time_s))
    return np.array(sample.position)


def assert_landed(vehicle):
    assert vehicle.source is SetpointSource.MOTORS_OFF and vehicle.simulator.on_ground
    assert vehicle.simulator.rigid_body[2] == pytest.approx(0.0, abs=1e-9)


@needs_peers
def test_hello_world_takes_off_hovers_and_lands(server):
    server = run_on(server, 'hello_world.py')
    (takeoff_s, name, request), = commands(server, 'takeoff')
    assert (request.height, name) == (pytest.approx(1.0), 'cf231')  # crazyflies[0]
    vehicle = server.swarm.vehicles[name]
    (land_s, _, _), = commands(server, 'land', name)
    hover = position_at(vehicle, takeoff_s + 2.5 + 0.3)
    np.testing.assert_allclose(hover, (0.0, 0.0, 1.0), atol=AT_REST_M)
    assert land_s - takeoff_s == pytest.approx(7.5, abs=0.5)  # the script's sleep
    assert_landed(vehicle)
    assert server.swarm.vehicles['cf5'].history[-1].position == (0.0, -0.5, 0.0)
    assert not server.refused


def figure8_csv() -> np.ndarray:
    """The rows of figure8.csv: duration, then x, y, z, yaw coefficients (8 each)."""
    rows = np.loadtxt(EXAMPLES / 'data' / 'figure8.csv', delimiter=',', skiprows=1,
                      usecols=range(33))
    return np.atleast_2d(rows)


def evaluate_csv(rows: np.ndarray, time_s: float) -> np.ndarray:
    """[m] the CSV's position at `time_s` from its start (float64, held after the end)."""
    for row in rows:
        if time_s <= row[0]:
            break
        time_s -= row[0]
    time_s = min(time_s, row[0])
    powers = time_s ** np.arange(8)
    return np.array([row[1 + 8 * axis:9 + 8 * axis] @ powers for axis in range(3)])


@needs_peers
def test_figure8_flies_the_uploaded_csv(server):
    server = run_on(server, 'figure8.py')
    rows = figure8_csv()
    duration = rows[:, 0].sum()
    for name, robot in server.robots.items():
        vehicle = server.swarm.vehicles[name]
        (_, _, upload), = commands(server, 'upload_trajectory', name)
        assert len(upload.pieces) == len(rows)
        (start_s, _, start), = commands(server, 'start_trajectory', name)
        assert start.relative and start.timescale == 1.0
        # relative: shifted to start where the vehicle hovers (initial position + 1 m)
        hover = np.add(robot.initial_position, (0.0, 0.0, 1.0))
        shift = hover - evaluate_csv(rows, 0.0)
        errors = [np.linalg.norm(np.subtract(s.position, evaluate_csv(rows, s.time_s - start_s)
                                             + shift))
                  for s in vehicle.history if start_s <= s.time_s <= start_s + duration]
        assert len(errors) > 0.9 * duration * 500
        assert max(errors) <= TRAJECTORY_TRACKING_M, name
        assert_landed(vehicle)
    # the firmware parameter the script sets on all (usd.logging) is a listed parameter
    assert server.get_parameter('all.params.usd.logging').value == 0
    assert not server.refused


@needs_peers
def test_swap_exchanges_two_vehicles_by_go_to(server):
    server = run_on(server, 'swap.py')
    go_tos = commands(server, 'go_to')
    assert len(go_tos) == 6
    for time_s, name, request in go_tos:
        goal = np.array([request.goal.x, request.goal.y, request.goal.z])
        end = time_s + request.duration.sec + request.duration.nanosec * 1e-9 + 0.3
        np.testing.assert_allclose(position_at(server.swarm.vehicles[name], end), goal,
                                   atol=AT_REST_M)
    # the first swap: cf5 went from y = -0.2 to y = +0.2, cf231 the other way
    swaps = {name: [request.goal.y for _, n, request in go_tos if n == name]
             for name in ('cf5', 'cf231')}
    assert swaps == {'cf5': [pytest.approx(-0.2), pytest.approx(0.2), pytest.approx(-0.2)],
                     'cf231': [pytest.approx(0.2), pytest.approx(-0.2), pytest.approx(0.2)]}
    for vehicle in server.swarm.vehicles.values():
        assert_landed(vehicle)
    assert not server.refused


@needs_peers
def test_the_command_serves_hello_world_and_records_it(tmp_path):
    from rosbags.highlevel import AnyReader
    out = tmp_path / 'cs2'
    server = subprocess.Popen(
        [sys.executable, '-m', 'quad_bringup.mission.fly', '--crazyswarm2', '--record', '--out',
         str(out)], env=example_environment(), stdout=subprocess.PIPE,
        stderr=subprocess.PIPE, text=True)
    try:
        run_example('hello_world.py')
    finally:
        server.send_signal(signal.SIGINT)
        stdout, stderr = server.communicate(timeout=60)
    assert server.returncode == 0, stderr[-3000:]
    with AnyReader([out / 'bag']) as reader:
        topics = {c.topic: c.msgtype for c in reader.connections}
        heights = [reader.deserialize(raw, c.msgtype).pose.position.z
                   for c, _, raw in reader.messages()
                   if c.topic == '/cf231/pose']
    assert topics['/cf231/status'] == 'crazyflie_interfaces/msg/Status'
    assert topics['/cf5/pose'] == 'geometry_msgs/msg/PoseStamped'
    assert topics['/tf'] == 'tf2_msgs/msg/TFMessage'
    assert max(heights) == pytest.approx(1.0, abs=AT_REST_M)
    # on the ground at the start; at the end landed (to the land's 4 cm, then dropped)
    assert heights[0] == pytest.approx(0.0, abs=1e-9) and heights[-1] <= 0.04 + 1e-6


@needs_peers
def test_cmd_full_state_streams_the_figure8_then_lands(server):
    server = run_on(server, 'cmd_full_state.py')
    vehicle = server.swarm.vehicles['cf231']
    streamed = [s for s in vehicle.history if s.source is SetpointSource.STREAMING]
    # the script streams figure8.csv at 30 Hz, offset 0.5 m up (where it took off to)
    rows = figure8_csv()
    assert streamed[-1].time_s - streamed[0].time_s == pytest.approx(rows[:, 0].sum(), abs=0.5)
    # The track's extent is the figure-8's, from its start (the hover point, 0.5 m up). How
    # closely it follows is the script's: its 30 Hz stream comes as timely as its process gets
    # the CPU (measured 10 to 30 cm behind a held setpoint on the loaded 2-core machine), so
    # only the shape is checked here; test_figure8 checks the tracking.
    start = np.array(streamed[0].setpoint)
    np.testing.assert_allclose(start, (0.0, 0.0, 0.5), atol=1e-6)
    flown = np.array([s.position for s in streamed]) - start
    planned = np.array([evaluate_csv(rows, t) for t in np.arange(0.0, rows[:, 0].sum(), 0.01)])
    np.testing.assert_allclose(np.ptp(flown, axis=0)[:2], np.ptp(planned, axis=0)[:2],
                               rtol=0.2)
    # notify_setpoints_stop and land are sent together without waiting: they may come in
    # either order (two services), and the vehicle lands either way
    services = [service for _, _, service, _ in server.commands]
    assert services[0] == 'takeoff'
    assert sorted(services[1:]) == ['land', 'notify_setpoints_stop']
    assert_landed(vehicle)
    assert not server.refused
