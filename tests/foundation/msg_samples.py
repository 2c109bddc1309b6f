"""One non-default instance of every quad_msgs type, shared by the in-process and the
cross-process tests."""
import array

import quad_msgs.msg as quad_msgs
from builtin_interfaces.msg import Time

MESSAGE_TYPES = ('PolynomialTrajectory', 'RotorSpeeds', 'TrackingError', 'PlannerStatus',
                 'TrajectoryStatus', 'SimStatus', 'ControlStatus')


def sample(type_name: str):
    """A message of `type_name` with every field set away from its default."""
    msg = getattr(quad_msgs, type_name)()
    msg.header.stamp = Time(sec=12, nanosec=345_678_901)
    msg.header.frame_id = 'map'
    if type_name == 'PolynomialTrajectory':
        msg.order = 7
        msg.segment_durations = array.array('d', [1.5, 2.25])
        for k, axis in enumerate(('x', 'y', 'z', 'yaw')):
            setattr(msg, axis, array.array('d', [k + 0.125 * i for i in range(16)]))
    elif type_name == 'RotorSpeeds':
        msg.rotor_speeds = [1700.0, 1800.5, 1900.25, 2000.125]
    elif type_name == 'TrackingError':
        msg.position_error.x, msg.velocity_error.y, msg.attitude_error.z = 0.01, -0.2, 0.03
        msg.angular_velocity_error.x = 0.5
        msg.position_error_norm = 0.01
    elif type_name == 'PlannerStatus':
        msg.state, msg.error_code = msg.FAILED, msg.ERROR_GOAL_OCCUPIED
        msg.message = 'goal (4, 4, 2) is inside an inflated obstacle'
        msg.goal.x, msg.start.z, msg.search_time_s, msg.expanded_nodes = 4.0, 1.0, 0.012, 1234
    elif type_name == 'TrajectoryStatus':
        msg.state, msg.message = msg.SUCCEEDED, 'ok'
        msg.segment_times_s = array.array('d', [1.0, 2.0, 3.5])
        msg.cost_mean, msg.binding_limit, msg.time_scale = 12.5, 'rotor_speed', 1.25
    elif type_name == 'SimStatus':
        msg.state, msg.mode, msg.on_ground = msg.CRASHED, msg.MODE_REAL_TIME, True
        msg.message, msg.steps, msg.command_timeouts = 'hit block 3', 2 ** 40, 7
    elif type_name == 'ControlStatus':
        msg.state, msg.message = msg.TRACKING, 'tracking'
        msg.position_error_rms, msg.commands, msg.saturated_commands = 0.004, 5000, 2
    return msg
