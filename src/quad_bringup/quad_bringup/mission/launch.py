"""Start the four nodes (and the recorder and the Foxglove bridge) of a mission: as separate
processes, each its console script with --ros-args --params-file, or all in this process on the
orchestrator's executor."""
from __future__ import annotations

import pathlib

from quad_bringup.view.foxglove_bridge import BRIDGE_NODE
from quad_bringup.view.foxglove_bridge import ros_arguments as bridge_arguments
from quad_bringup.mission.mission import ONBOARD, Mission, parameter_files
from quad_bringup.mission.processes import NodeProcess, StopTimeouts, stop_all
from quad_tools.record import RECORDER_NODE
from quad_common import names

# Node name -> (its package, its console script).
SCRIPTS = {names.PLANNER_NODE: (names.PLANNER_NODE, 'quad-planner-node'),
           names.TRAJECTORY_NODE: (names.TRAJECTORY_NODE, 'quad-trajectory-node'),
           names.CONTROLLER_NODE: (names.CONTROLLER_NODE, 'quad-controller-node'),
           names.SIM_NODE: (names.SIM_NODE, 'quad-sim-node')}
# An onboard swarm's simulator node: quad_sim with every vehicle's controller in its step.
ONBOARD_PACKAGE, ONBOARD_SCRIPT = 'quad_onboard', 'quad-onboard-node'
BRINGUP_PACKAGE = 'quad_bringup'
TOOLS_PACKAGE = 'quad_tools'  # quad-record's package (ros2 run quad_tools quad-record)
# [nice levels] how far below the other nodes the lock-step loop (sim and controller) runs in
# separate processes. The loop never sleeps, so at equal priority it held the planner and the
# trajectory server to a third of a core while they planned: on 2 cores, 1 of 8 replanning events
# came in force against 7 of 8 at 10 below (benchmarks/replanning.py, same run, docs/step-loop.md).
# Real time keeps equal priorities: there the loop's pace is the wall clock's.
LOOP_NICENESS = 10
LOOP_NODES = (names.CONTROLLER_NODE, names.SIM_NODE)

LOG_DIR = 'logs'


class GraphStartError(RuntimeError):
    """A node could not be started (its parameters were rejected, its script is missing)."""


def ros_arguments(mission: Mission, node_name: str, generated: pathlib.Path) -> list:
    arguments = ['--ros-args']
    for path in parameter_files(mission, node_name, generated):
        arguments += ['--params-file', str(path)]
    return arguments


class ProcessGraph:
    """Each node in its own process; logs in DIR/logs/<node>.log."""

    def __init__(self, mission: Mission, generated: pathlib.Path, env=None):
        log_dir = mission.out_dir / LOG_DIR
        self.nodes = []
        self.recorder = None
        try:
            lock_step = mission.real_time_factor is None
            for node_name in mission.node_names:
                niceness = LOOP_NICENESS if lock_step and node_name in LOOP_NODES else 0
                package, script = SCRIPTS[node_name]
                if node_name == names.SIM_NODE and mission.control == ONBOARD:
                    package, script = ONBOARD_PACKAGE, ONBOARD_SCRIPT
                self.nodes.append(NodeProcess(
                    node_name, package, script,
                    ros_arguments(mission, node_name, generated), log_dir / f'{node_name}.log',
                    env, niceness))
            if mission.record:
                self.recorder = NodeProcess(
                    RECORDER_NODE, TOOLS_PACKAGE, 'quad-record',
                    ['-o', mission.bag_path, '--use-sim-time'],
                    log_dir / f'{RECORDER_NODE}.log', env)
            if mission.foxglove_port is not None:
                self.nodes.append(NodeProcess(
                    BRIDGE_NODE, BRINGUP_PACKAGE, 'quad-foxglove',
                    ['--port', mission.foxglove_port, '--use-sim-time'],
                    log_dir / f'{BRIDGE_NODE}.log', env))
        except FileNotFoundError as error:
            self.stop()
            raise GraphStartError(str(error)) from None

    def add_to(self, executor) -> None:
        """Nothing runs in this process."""

    def exited(self) -> list:
        """(NodeProcess, exit code) of every process that has ended (quad_bringup.mission.flight
        restarts a node or ends the mission on it)."""
        processes = self.nodes + ([self.recorder] if self.recorder else [])
        return [(p, p.exit_code()) for p in processes if p.exit_code() is not None]

    def process(self, name: str) -> NodeProcess:
        return next(p for p in self.nodes if p.name == name)

    def pids(self) -> dict:
        """Node name -> process id."""
        return {p.name: p.pid for p in self.nodes + ([self.recorder] if self.recorder else [])}

    def stop(self, timeouts: StopTimeouts = StopTimeouts()) -> dict:
        """Nodes first, then the recorder, so the bag sees the end; name -> how it ended."""
        ended = stop_all(self.nodes, timeouts)
        if self.recorder is not None:
            ended.update(stop_all([self.recorder], timeouts))
        return ended


class InProcessGraph:
    """The four nodes (and a recorder) in this process, on the given context."""

    def __init__(self, mission: Mission, generated: pathlib.Path, context):
        from rclpy.node import Node

        from quad_bringup.view.foxglove_bridge import FoxgloveBridge
        from quad_tools.foxglove_view import FoxgloveViewError
        from quad_tools.recorder import BagRecorder
        from quad_common.parameters import ParameterError
        from quad_config.fields import ConfigError
        from quad_control.node import ControllerNode
        from quad_onboard.node import OnboardSimulatorNode
        from quad_planner.node import PlannerNode
        from quad_sim.node import SimulatorNode
        from quad_trajectory.node import TrajectoryNode
        classes = {names.PLANNER_NODE: PlannerNode, names.TRAJECTORY_NODE: TrajectoryNode,
                   names.CONTROLLER_NODE: ControllerNode, names.SIM_NODE: SimulatorNode}
        if mission.control == ONBOARD:
            classes[names.SIM_NODE] = OnboardSimulatorNode
        self.nodes = []
        self.recorder = None
        self._executor = None
        try:
            for node_name in mission.node_names:
                self.nodes.append(classes[node_name](
                    context=context, cli_args=ros_arguments(mission, node_name, generated)))
            if mission.foxglove_port is not None:
                node_name = BRIDGE_NODE
                self.nodes.append(FoxgloveBridge(
                    context=context, cli_args=bridge_arguments(mission.foxglove_port)))
        except (ConfigError, ParameterError, FoxgloveViewError) as error:
            self.stop()
            raise GraphStartError(f'{node_name}: {error}') from None
        if mission.record:
            recorder_node = Node(RECORDER_NODE, context=context, cli_args=[
                '--ros-args', '-p', 'use_sim_time:=true'])
            self.nodes.append(recorder_node)
            self.recorder = BagRecorder(recorder_node, mission.bag_path)

    def add_to(self, executor) -> None:
        self._executor = executor
        for node in self.nodes:
            executor.add_node(node)

    def exited(self) -> list:
        """Nothing ends on its own in this process (a node's error is the orchestrator's)."""
        return []

    def pids(self) -> dict:
        return {}

    def stop(self, timeouts: StopTimeouts = StopTimeouts()) -> dict:
        if self.recorder is not None:
            self.recorder.close()
        ended = {}
        for node in self.nodes:
            close = getattr(node, 'close', None)
            if close is not None:
                close()
            ended[node.get_name()] = 'destroyed'
            if self._executor is not None:
                self._executor.remove_node(node)
            node.destroy_node()
        self.nodes = []
        return ended
