"""quad_trajectory node: the planner's waypoints in, a minimum-snap trajectory out.

Subscribes /planned_path (nav_msgs/Path, latched); for every path builds the trajectory
(quad_trajectory.builder.build_trajectory with TrajectoryConfig, config/trajectory.yaml) and
publishes, all latched: /trajectory (quad_msgs/PolynomialTrajectory, stamp = start time on the
node clock, start_delay_s after the build: sim time under use_sim_time), /trajectory_path (dense
nav_msgs/Path for RViz) and /trajectory/status (IDLE at start-up, BUILDING, then SUCCEEDED with
the figures or FAILED with the error code; a failed build publishes no trajectory and the node
waits for the next path). The collision check uses the planner's map (/occupancy_map, latched):
resolution and margin have one home, the planner. The vehicle limits are those of the `vehicle`
parameter; when /vehicle_description (the simulator's vehicle) differs, every build fails with
ERROR_VEHICLE_MISMATCH naming the fields.
"""
import traceback

from nav_msgs.msg import Path
from quad_msgs.msg import OccupancyMap as OccupancyMapMsg
from quad_msgs.msg import PolynomialTrajectory, TrajectoryStatus
from rclpy.duration import Duration
from rclpy.node import Node
from std_msgs.msg import String

from quad_common import names
from quad_common.node_main import run_node
from quad_common.occupancy_maps import OccupancyMapMessageError, occupancy_map_from_msg
from quad_common.parameters import declare_parameters
from quad_common.qos import LATCHED
from quad_common.trajectories import trajectory_to_msg
from quad_common.vehicle_description import VehicleCheck
from quad_model.vehicle import load_vehicle
from quad_trajectory import conversions
from quad_trajectory.builder import build_trajectory, warm_up
from quad_trajectory.config import TrajectoryConfig
from quad_trajectory.errors import TrajectoryError, TrajectoryErrorCode


class TrajectoryNode(Node):
    """The trajectory server; raises ConfigError/ParameterError for unusable parameters."""

    def __init__(self, **node_kwargs):
        super().__init__(names.TRAJECTORY_NODE, **node_kwargs)
        self.config = declare_parameters(self, TrajectoryConfig)
        self.vehicle = load_vehicle(self.config.vehicle)
        self.vehicle_check = VehicleCheck(self.vehicle)
        self.occupancy_map = None
        self._trajectory_publisher = self.create_publisher(PolynomialTrajectory,
                                                           names.TRAJECTORY, LATCHED)
        self._path_publisher = self.create_publisher(Path, names.TRAJECTORY_PATH, LATCHED)
        self._status_publisher = self.create_publisher(TrajectoryStatus,
                                                       names.TRAJECTORY_STATUS, LATCHED)
        warm_up_s = warm_up(self.config, with_collision_check=self.config.collision_check)
        self.create_subscription(String, names.VEHICLE_DESCRIPTION, self._on_vehicle, LATCHED)
        if self.config.collision_check:
            self.create_subscription(OccupancyMapMsg, names.OCCUPANCY_MAP, self._on_map, LATCHED)
        self.create_subscription(Path, names.PLANNED_PATH, self._on_path, LATCHED)
        self._status_publisher.publish(conversions.idle_status(self._now()))
        check = (f'collision check on {names.OCCUPANCY_MAP}' if self.config.collision_check
                 else 'no collision check')
        self.get_logger().info(f'ready ({self.vehicle.name}, {check}; warm-up '
                               f'{1e3 * warm_up_s:.1f} ms)')

    def _now(self):
        return self.get_clock().now().to_msg()

    def _on_vehicle(self, msg: String) -> None:
        problem = self.vehicle_check.update(msg.data)
        if problem:
            self._fail(TrajectoryErrorCode.VEHICLE_MISMATCH, problem, 0)

    def _on_map(self, msg: OccupancyMapMsg) -> None:
        try:
            self.occupancy_map = occupancy_map_from_msg(msg)
        except OccupancyMapMessageError as error:
            self.get_logger().warning(f'ignored an unusable {names.OCCUPANCY_MAP}: {error}')
            return
        grid = self.occupancy_map
        self.get_logger().info(f'occupancy map from {msg.source or "the planner"}: '
                               f'{"x".join(map(str, grid.shape))} at {grid.resolution:g} m, '
                               f'margin {grid.margin:g} m')

    def _check_inputs(self) -> None:
        """TrajectoryError for what stops every build: a vehicle mismatch, no map yet."""
        if self.vehicle_check.problem:
            raise TrajectoryError(TrajectoryErrorCode.VEHICLE_MISMATCH,
                                  self.vehicle_check.problem)
        if self.config.collision_check and self.occupancy_map is None:
            raise TrajectoryError(TrajectoryErrorCode.NO_MAP,
                                  f'no {names.OCCUPANCY_MAP} from the planner yet: the '
                                  'trajectory cannot be checked for collisions')

    def _on_path(self, msg: Path) -> None:
        count = len(msg.poses)
        self._status_publisher.publish(conversions.building_status(count, self._now()))
        try:
            self._check_inputs()
            waypoints = conversions.waypoints_from_path(msg)
            result = build_trajectory(waypoints, self.config, self.occupancy_map, self.vehicle)
        except TrajectoryError as error:
            self._fail(error.code, error.message, count)
            return
        except Exception as error:  # the node must survive any path, and say why
            self.get_logger().error(traceback.format_exc())
            self._fail(TrajectoryErrorCode.INTERNAL, f'internal error: {error!r}', count)
            return
        start = (self.get_clock().now() + Duration(seconds=self.config.start_delay_s)).to_msg()
        self._trajectory_publisher.publish(trajectory_to_msg(result.trajectory, start))
        self._path_publisher.publish(conversions.path_from_trajectory(
            result.trajectory, start, self.config.path_sample_step_s))
        self._status_publisher.publish(conversions.status_from_result(result, self._now()))
        self.get_logger().info(
            f'trajectory: {result.num_waypoints} waypoints, {result.total_time_s:.2f} s, '
            f'cost {result.cost_mean:.4g}, {result.iterations} iterations, time scale '
            f'{result.time_scale:.3f} ({result.binding_limit or "no limit"} binding), '
            f'{result.repair_rounds} repair rounds, {1e3 * result.solve_time_s:.1f} ms')

    def _fail(self, code, message: str, num_waypoints: int) -> None:
        self.get_logger().warning(
            f'trajectory failed ({TrajectoryErrorCode(code).name}): {message}')
        self._status_publisher.publish(conversions.status_from_error(code, message,
                                                                     num_waypoints,
                                                                     self._now()))


def main(args=None) -> int:
    return run_node(TrajectoryNode, args=args)


if __name__ == '__main__':
    raise SystemExit(main())
