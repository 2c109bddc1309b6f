"""quad_trajectory node: the planner's waypoints in, a minimum-snap trajectory out.

Subscribes /planned_path (nav_msgs/Path, latched); for every path builds the trajectory
(quad_trajectory.builder.build_trajectory with TrajectoryConfig, config/trajectory.yaml) and
publishes, all latched: /trajectory (quad_msgs/PolynomialTrajectory, stamp = start time on the
node clock, start_delay_s after the build: sim time under use_sim_time), /trajectory_path (dense
nav_msgs/Path for RViz) and /trajectory/status (IDLE at start-up, BUILDING, then SUCCEEDED with
the figures or FAILED with the error code; a failed build publishes no trajectory and the node
waits for the next path).
"""
import traceback

from nav_msgs.msg import Path
from quad_msgs.msg import PolynomialTrajectory, TrajectoryStatus
from rclpy.duration import Duration
from rclpy.node import Node

from quad_common import names
from quad_common.config import ConfigError
from quad_common.node_main import run_node
from quad_common.parameters import declare_parameters
from quad_common.qos import LATCHED
from quad_planner.occupancy import OccupancyMapError
from quad_planner.world import WorldFileError
from quad_sim.params import CrazyflieParams
from quad_trajectory import conversions
from quad_trajectory.builder import build_trajectory, warm_up
from quad_trajectory.collision import load_occupancy_map
from quad_trajectory.config import TrajectoryConfig
from quad_trajectory.errors import TrajectoryError, TrajectoryErrorCode


class TrajectoryNode(Node):
    """The trajectory server; raises ConfigError/ParameterError for unusable parameters."""

    def __init__(self, **node_kwargs):
        super().__init__(names.TRAJECTORY_NODE, **node_kwargs)
        self.config = declare_parameters(self, TrajectoryConfig)
        self.occupancy_map = self._load_map(self.config)
        self.vehicle = self._load_vehicle(self.config)
        self._trajectory_publisher = self.create_publisher(PolynomialTrajectory,
                                                           names.TRAJECTORY, LATCHED)
        self._path_publisher = self.create_publisher(Path, names.TRAJECTORY_PATH, LATCHED)
        self._status_publisher = self.create_publisher(TrajectoryStatus,
                                                       names.TRAJECTORY_STATUS, LATCHED)
        warm_up_s = warm_up(self.config, self.occupancy_map)
        self.create_subscription(Path, names.PLANNED_PATH, self._on_path, LATCHED)
        self._status_publisher.publish(conversions.idle_status(self._now()))
        check = ('collision check on ' + self.config.world_file if self.occupancy_map
                 else 'no collision check')
        self.get_logger().info(f'ready ({check}; warm-up {1e3 * warm_up_s:.1f} ms)')

    @staticmethod
    def _load_map(config: TrajectoryConfig):
        if not config.world_file:
            return None
        try:
            return load_occupancy_map(config.world_file, config.map_resolution_m,
                                      config.map_margin_m)
        except WorldFileError as error:
            raise ConfigError(f'parameter world_file: {error}') from None
        except OccupancyMapError as error:
            raise ConfigError(f'parameter map_resolution_m/map_margin_m: {error}') from None

    @staticmethod
    def _load_vehicle(config: TrajectoryConfig) -> CrazyflieParams:
        if not config.vehicle_file:
            return CrazyflieParams()
        try:
            return CrazyflieParams.from_yaml(config.vehicle_file)
        except ConfigError as error:
            raise ConfigError(f'parameter vehicle_file: {error}') from None

    def _now(self):
        return self.get_clock().now().to_msg()

    def _on_path(self, msg: Path) -> None:
        count = len(msg.poses)
        self._status_publisher.publish(conversions.building_status(count, self._now()))
        try:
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
        self._trajectory_publisher.publish(conversions.trajectory_to_msg(result.trajectory,
                                                                         start))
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
