"""quad_planner node: goals in, a latched waypoint Path and a status for every request out.

Subscribes /goal_pose (geometry_msgs/PoseStamped) and, while a goal waits for its start, /odom
(nav_msgs/Odometry: the next position is the start of the plan); serves nav_msgs/srv/GetPlan
on ~/plan for an explicit start and goal (answered, not published on /planned_path). Publishes
/planned_path (the pruned waypoints), /planner/grid_path (the full A* cell path, for RViz and
the flight report), /planner/status, /world_markers and /occupancy_map (the inflated map, built
once here and shared with the trajectory server and the tools), all latched. A bad goal gets a
FAILED status with its code and the node waits for the next one. Parameters: PlannerConfig
(config/planner.yaml).
"""
import traceback

import numpy as np
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry, Path
from nav_msgs.srv import GetPlan
from quad_msgs.msg import OccupancyMap as OccupancyMapMsg
from quad_msgs.msg import PlannerStatus
from rclpy.clock import Clock as RosClock
from rclpy.clock import ClockType
from rclpy.node import Node
from visualization_msgs.msg import MarkerArray

from quad_common import names
from quad_common.node_main import run_node
from quad_common.occupancy_maps import occupancy_map_to_msg
from quad_common.odometry import OdometryError, decode_odometry
from quad_common.parameters import declare_parameters
from quad_common.qos import LATCHED, STREAM
from quad_config.fields import ConfigError
from quad_planner import conversions
from quad_planner.config import PlannerConfig
from quad_planner.errors import PlanningError, PlanningErrorCode
from quad_planner.planner import Planner
from quad_world.occupancy import OccupancyMapError
from quad_world.world import WorldFileError

PLAN_SERVICE = '~/plan'


class PlannerNode(Node):
    """The planner node; raises ConfigError/ParameterError for unusable parameters."""

    def __init__(self, **node_kwargs):
        super().__init__(names.PLANNER_NODE, **node_kwargs)
        self.config = declare_parameters(self, PlannerConfig)
        self.planner = self._build_planner(self.config)
        self._pending_goal = None      # (3,) [m] a goal waiting for its start from /odom
        self._odometry = None          # the /odom subscription, only while a goal waits
        self._odometry_deadline = None
        self._path_publisher = self.create_publisher(Path, names.PLANNED_PATH, LATCHED)
        self._grid_path_publisher = self.create_publisher(Path, names.GRID_PATH, LATCHED)
        self._status_publisher = self.create_publisher(PlannerStatus, names.PLANNER_STATUS,
                                                       LATCHED)
        self._marker_publisher = self.create_publisher(MarkerArray, names.WORLD_MARKERS, LATCHED)
        self._map_publisher = self.create_publisher(OccupancyMapMsg, names.OCCUPANCY_MAP, LATCHED)
        self.create_subscription(PoseStamped, names.GOAL_POSE, self._on_goal, STREAM)
        self.create_service(GetPlan, PLAN_SERVICE, self._on_plan_request)
        stamp = self._now()
        self._marker_publisher.publish(
            conversions.world_to_markers(self.planner.world, stamp, self.config.frame_id))
        grid = self.planner.map
        self._map_publisher.publish(occupancy_map_to_msg(
            grid, self.get_clock().now().nanoseconds, source=str(self.planner.world.source),
            frame_id=self.config.frame_id))
        summary = (f'map {"x".join(map(str, grid.shape))} at {grid.resolution:g} m, margin '
                   f'{grid.margin:g} m, {100 * grid.occupied.mean():.1f}% occupied, built in '
                   f'{1e3 * self.planner.map_time_s:.1f} ms')
        self._status_publisher.publish(
            conversions.idle_status(self.planner.map_time_s, stamp, self.config.frame_id,
                                    summary))
        self.get_logger().info(f'{self.config.world_file}: {summary}; kernels ready in '
                               f'{self.planner.compile_time_s:.2f} s')

    @staticmethod
    def _build_planner(config: PlannerConfig) -> Planner:
        if not config.world_file:
            raise ConfigError('parameter world_file: required (a world JSON file, e.g. '
                              'config/worlds/default.json)')
        try:
            return Planner.from_config(config)
        except WorldFileError as error:
            raise ConfigError(f'parameter world_file: {error}') from None
        except OccupancyMapError as error:
            raise ConfigError(f'parameter resolution/margin: {error}') from None

    def _now(self):
        return self.get_clock().now().to_msg()

    # -- goals: the start is the next /odom ------------------------------------------------
    #
    # /odom runs at the control rate, and every subscriber of it costs the lock-step loop of sim
    # and controller a delivery per step (measured: a real-time factor of 4.5 fell to 3.9 with one
    # more). The planner needs it only for the start of a plan, so it subscribes when a goal comes
    # and unsubscribes once the next odometry arrived (or did not within odometry_timeout_s).

    def _on_goal(self, msg: PoseStamped) -> None:
        goal = np.array([msg.pose.position.x, msg.pose.position.y, msg.pose.position.z])
        try:
            goal = conversions.position_from_pose(msg, self.config.frame_id, 'goal')
        except PlanningError as error:
            self._fail(error.code, error.message, None, goal)
            return
        self._pending_goal = goal
        if self._odometry is None:
            self._odometry = self.create_subscription(Odometry, names.ODOM, self._on_odometry,
                                                      STREAM, raw=True)
            self._odometry_deadline = self.create_timer(
                self.config.odometry_timeout_s, self._on_odometry_timeout,
                clock=RosClock(clock_type=ClockType.STEADY_TIME))

    def _stop_listening(self) -> None:
        self.destroy_subscription(self._odometry)
        self.destroy_timer(self._odometry_deadline)
        self._odometry = self._odometry_deadline = None

    def _on_odometry(self, data: bytes) -> None:
        if self._pending_goal is None:
            return
        goal, self._pending_goal = self._pending_goal, None
        self._stop_listening()
        try:
            start = np.array(decode_odometry(data, self.config.frame_id).position)
        except OdometryError as error:
            self._fail(PlanningErrorCode.NO_ODOMETRY,
                       f'{names.ODOM} cannot give the start: {error}', None, goal)
            return
        result = self._plan(start, goal)
        if result is not None:
            stamp = self._now()
            self._grid_path_publisher.publish(
                conversions.path_to_msg(result.path, stamp, self.config.frame_id))
            self._path_publisher.publish(
                conversions.path_to_msg(result.waypoints, stamp, self.config.frame_id))

    def _on_odometry_timeout(self) -> None:
        goal, self._pending_goal = self._pending_goal, None
        self._stop_listening()
        self._fail(PlanningErrorCode.NO_ODOMETRY,
                   f'no {names.ODOM} within {self.config.odometry_timeout_s:g} s: the start of '
                   'a plan is the next odometry position', None, goal)

    def _on_plan_request(self, request, response):
        response.plan.header.frame_id = self.config.frame_id
        response.plan.header.stamp = self._now()
        try:
            start = conversions.position_from_pose(request.start, self.config.frame_id, 'start')
            goal = conversions.position_from_pose(request.goal, self.config.frame_id, 'goal')
        except PlanningError as error:
            self._fail(error.code, error.message, None, None)
            return response
        result = self._plan(start, goal)
        if result is not None:
            response.plan = conversions.path_to_msg(result.waypoints, self._now(),
                                                    self.config.frame_id)
        return response

    def _plan(self, start, goal):
        """The PlanResult (SUCCEEDED published), or None (FAILED published)."""
        frame_id = self.config.frame_id
        self._status_publisher.publish(conversions.planning_status(
            start, goal, self.planner.map_time_s, self._now(), frame_id))
        try:
            result = self.planner.plan(start, goal)
        except PlanningError as error:
            self._fail(error.code, error.message, start, goal)
            return None
        except Exception as error:  # the node must survive any request, and say why
            self.get_logger().error(traceback.format_exc())
            self._fail(PlanningErrorCode.INTERNAL, f'internal error: {error!r}', start, goal)
            return None
        self._status_publisher.publish(conversions.status_from_result(result, self._now(),
                                                                      frame_id))
        self.get_logger().info(f'planned: {result.num_waypoints} waypoints, '
                               f'{result.waypoints_length_m:.2f} m, '
                               f'{1e3 * result.planning_time_s:.1f} ms')
        return result

    def _fail(self, code, message: str, start, goal) -> None:
        self.get_logger().warning(f'planning failed ({PlanningErrorCode(code).name}): {message}')
        self._status_publisher.publish(conversions.status_from_error(
            code, message, start, goal, self.planner.map_time_s, self._now(),
            self.config.frame_id))


def main(args=None) -> int:
    return run_node(PlannerNode, args=args)


if __name__ == '__main__':
    raise SystemExit(main())
