"""quad-onboard-node: the swarm's simulator with every vehicle's controller on board.

The simulator node of quad_sim (its parameters, its world file with `vehicles`, its per-vehicle
topics: quad_sim.node) with an onboard law injected: each control period, every vehicle's
SE(3) law (quad_onboard.laws, one compiled call for all) computes its rotor speeds from its state
inside the simulator's step, with no message and no DDS round trip, as the Crazyflie's firmware
does on board and as Crazyswarm2's crazyflie_sim does. The topics carry what a real swarm's radio
would:
- down: /cfN/trajectory (quad_msgs/PolynomialTrajectory, LATCHED: the trajectory server's),
  scheduled from its stamp (the switch time);
- up: /cfN/odom and /cfN/pose at telemetry_rate_hz (100 Hz), and /cfN/control/status (LATCHED:
  the law's mode and the trajectory in force, on every change and every status_period_s of sim
  time), besides the simulator's own.
The node is named quad_sim (the simulator's parameters apply) and also declares the controller's
gains (quad_control.config.ControllerGains: config/controller.yaml's, one set for every vehicle).
A malformed trajectory is refused with a warning in the vehicle's status, the one in force kept.
A world without `vehicles` is one vehicle on board, on the global topics (/odom, /pose,
/trajectory, /control/status).
"""
from __future__ import annotations

from quad_msgs.msg import ControlStatus, PolynomialTrajectory

from quad_common import names
from quad_common.node_main import run_node
from quad_common.parameters import declare_parameters
from quad_common.qos import LATCHED
from quad_common.stamps import stamp_to_nanoseconds
from quad_common.trajectories import TrajectoryMessageError, trajectory_from_msg
from quad_control.config import ControllerGains
from quad_control.conversions import control_status_msg
from quad_control.reference import ControlMode
from quad_control.status import ControlStatusReport
from quad_onboard.laws import OnboardLaws
from quad_sim.node import SimulatorNode

_MODE_TEXT = {
    ControlMode.WAITING: 'on board: waiting for the first step',
    ControlMode.HOVERING: 'on board: no trajectory: hovering at the start',
    ControlMode.TRACKING: 'on board: tracking the trajectory',
    ControlMode.HOLDING: 'on board: trajectory ended: holding its final point',
}


class OnboardControl:
    """The onboard law the simulator node steps (its `onboard` hook): attach, then commands."""

    def __init__(self):
        self.laws = None
        self._messages = []

    def attach(self, node, vehicle_names, params) -> None:
        """Create the law of every vehicle and its topics on the simulator node `node`."""
        self.node = node
        self.names = tuple(vehicle_names)
        gains = declare_parameters(node, ControllerGains)
        self.laws = OnboardLaws(params, gains)
        self._status_period_ns = round(node.config.status_period_s * 1e9)
        self._status_due_ns = [0] * len(self.names)
        self._modes = [ControlMode.WAITING] * len(self.names)
        self._messages = [_MODE_TEXT[ControlMode.WAITING]] * len(self.names)
        self._time_ns = 0
        self._accepted = [None] * len(self.names)  # the last trajectory scheduled, per vehicle
        self._status_pubs = []
        for index, name in enumerate(self.names):
            node.create_subscription(
                PolynomialTrajectory, names.vehicle_topic(name, names.TRAJECTORY),
                lambda msg, index=index: self._on_trajectory(index, msg), LATCHED)
            self._status_pubs.append(node.create_publisher(
                ControlStatus, names.vehicle_topic(name, names.CONTROL_STATUS), LATCHED))

    def commands(self, time_ns: int, rigid_bodies):
        """(n, 4) [rad/s] every vehicle's rotor speeds for its state at `time_ns`."""
        self._time_ns = time_ns
        speeds = self.laws.commands(time_ns, rigid_bodies)
        for index, mode in enumerate(self.laws.modes):
            if mode != self._modes[index]:
                self._modes[index] = mode
                self._messages[index] = _MODE_TEXT[mode]
                self._publish_status(index)
            elif time_ns >= self._status_due_ns[index]:
                self._publish_status(index)
        return speeds

    def _on_trajectory(self, index: int, msg: PolynomialTrajectory) -> None:
        try:
            if msg.header.frame_id not in ('', names.MAP_FRAME):
                raise TrajectoryMessageError(f'trajectory frame {msg.header.frame_id!r} is not '
                                             f'the map frame {names.MAP_FRAME!r}')
            trajectory = trajectory_from_msg(msg)
        except TrajectoryMessageError as error:
            self._messages[index] = f'rejected a trajectory, keeping the previous one: {error}'
            self.node.get_logger().warning(f'{self.names[index]}: {self._messages[index]}')
        else:
            stamp_ns = stamp_to_nanoseconds(msg.header.stamp)
            scheduled = self._accepted[index] = self.laws.submit(index, trajectory, stamp_ns,
                                                                 self._time_ns)
            late = '' if scheduled.start_time * 1e9 <= stamp_ns else (
                f' ({(self._time_ns - stamp_ns) * 1e-9:.3f} s late: started on arrival)')
            self._messages[index] = (
                f'trajectory received: {trajectory.num_segments} segments, '
                f'{trajectory.duration:.3f} s from t = {scheduled.start_time:.3f} s{late}')
        self._publish_status(index)

    def _publish_status(self, index: int) -> None:
        schedule = self.laws.schedules[index]
        active, accepted = schedule.active, self._accepted[index]
        norm = self.laws.position_error_norm(index)
        report = ControlStatusReport(
            time=self._time_ns * 1e-9, mode=self._modes[index], message=self._messages[index],
            trajectory_stamp_ns=active.stamp_ns if active else 0,
            trajectory_start_s=active.start_time if active else 0.0,
            trajectory_end_s=active.end_time if active else 0.0,
            position_error_norm=norm, position_error_rms=0.0, position_error_max=0.0,
            commands=self.laws.commands_computed, saturated_commands=0,
            accepted_stamp_ns=accepted.stamp_ns if accepted else 0,
            accepted_start_s=accepted.start_time if accepted else 0.0)
        self._status_pubs[index].publish(control_status_msg(report))
        self._status_due_ns[index] = self._time_ns + self._status_period_ns


class OnboardSimulatorNode(SimulatorNode):
    """The simulator node with OnboardControl injected (see the module docstring)."""

    def __init__(self, **node_kwargs):
        super().__init__(onboard=OnboardControl(), **node_kwargs)


def main(args=None) -> int:
    return run_node(OnboardSimulatorNode, args=args)


if __name__ == '__main__':
    raise SystemExit(main())
