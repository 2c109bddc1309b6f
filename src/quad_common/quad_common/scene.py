"""What RViz and Foxglove draw of the vehicle: /tf, /tf_static, the vehicle's marker, the path it
flew and the reference point (ROS messages; the simulator and the controller publish them).

The simulator has the state, so it broadcasts map -> base_link (VehicleScene), decimated to
tf_rate_hz of sim time, each transform stamped exactly as the /odom message of the same state;
its per-period cost is one integer comparison when nothing is due. /tf_static (latched) holds
map -> odom (identity: the simulated odometry does not drift) and base_link -> rotor_i at each
rotor hub of the vehicle's layout. /vehicle_marker (latched, in base_link and frame-locked, so a
viewer moves it with the tf) draws the body, the arms, the rotor discs coloured by spin direction,
the rotor numbers and an arrow along +x, to the vehicle's real arm length and layout.
/flown_path (nav_msgs/Path, latched) is the track: one pose per 1 / flown_path_rate_hz of sim
time, the newest flown_path_duration_s of them, republished at flown_path_publish_rate_hz.
"""
from __future__ import annotations

import collections
import math

from geometry_msgs.msg import Point, PoseStamped, TransformStamped
from nav_msgs.msg import Path
from std_msgs.msg import ColorRGBA
from tf2_msgs.msg import TFMessage
from visualization_msgs.msg import Marker, MarkerArray

from quad_common import names
from quad_common.decimation import Decimator
from quad_common.qos import LATCHED, STREAM, TF, TF_STATIC
from quad_common.stamps import set_stamp
from quad_model.vehicle import VehicleParams

# Drawing proportions, in arm lengths (VehicleParams has no propeller size: the Crazyflie's
# 45 mm propellers on 46 mm arms make a disc radius of about half an arm).
ROTOR_RADIUS_ARMS = 0.5
BODY_SIZE_ARMS = (0.6, 0.6, 0.25)
LINE_WIDTH_ARMS = 0.08
DISC_THICKNESS_ARMS = 0.05
LABEL_HEIGHT_ARMS = 0.35
REFERENCE_DIAMETER_ARMS = 1.0
VEHICLE_NAMESPACE = 'vehicle'
CLOCKWISE_COLOR = (0.9, 0.3, 0.2, 0.8)          # rotor_directions +1 (seen from above)
COUNTER_CLOCKWISE_COLOR = (0.2, 0.5, 0.95, 0.8)  # rotor_directions -1
BODY_COLOR = (0.15, 0.15, 0.15, 1.0)
HEADING_COLOR = (0.1, 0.8, 0.2, 1.0)
REFERENCE_COLOR = (1.0, 0.8, 0.0, 0.6)


def _color(rgba) -> ColorRGBA:
    return ColorRGBA(r=rgba[0], g=rgba[1], b=rgba[2], a=rgba[3])


def transform(parent: str, child: str, translation=(0.0, 0.0, 0.0),
              rotation=(0.0, 0.0, 0.0, 1.0), stamp_ns: int = 0) -> TransformStamped:
    """A TransformStamped from `parent` to `child` ([m]; quaternion x, y, z, w)."""
    msg = TransformStamped()
    msg.header.frame_id, msg.child_frame_id = parent, child
    set_stamp(msg.header.stamp, stamp_ns)
    fill_transform(msg, translation, rotation)
    return msg


def fill_transform(msg: TransformStamped, translation, rotation) -> None:
    t, q = msg.transform.translation, msg.transform.rotation
    t.x, t.y, t.z = (float(v) for v in translation)
    q.x, q.y, q.z, q.w = (float(v) for v in rotation)


def static_transforms(params: VehicleParams) -> TFMessage:
    """map -> odom (identity) and base_link -> rotor_i at each rotor hub (body frame FLU)."""
    transforms = [transform(names.MAP_FRAME, names.ODOM_FRAME)]
    transforms += [transform(names.BASE_FRAME, names.rotor_frame(i), position)
                   for i, position in enumerate(params.rotor_positions)]
    return TFMessage(transforms=transforms)


def _marker(marker_id: int, marker_type: int, frame_id: str, scale, rgba) -> Marker:
    marker = Marker()
    marker.header.frame_id = frame_id
    marker.ns = VEHICLE_NAMESPACE
    marker.id = marker_id
    marker.type = marker_type
    marker.action = Marker.ADD
    marker.pose.orientation.w = 1.0
    marker.scale.x, marker.scale.y, marker.scale.z = (float(v) for v in scale)
    marker.color = _color(rgba)
    marker.frame_locked = True
    return marker


def vehicle_markers(params: VehicleParams, frame_id: str = names.BASE_FRAME) -> MarkerArray:
    """The vehicle in its body frame: body, arms, rotor discs, rotor numbers, heading arrow."""
    arm = params.arm_length
    body = _marker(0, Marker.CUBE, frame_id, [s * arm for s in BODY_SIZE_ARMS], BODY_COLOR)
    arms = _marker(1, Marker.LINE_LIST, frame_id, (LINE_WIDTH_ARMS * arm, 0, 0), BODY_COLOR)
    for position in params.rotor_positions:
        arms.points += [Point(), Point(x=float(position[0]), y=float(position[1]),
                                       z=float(position[2]))]
    heading = _marker(2, Marker.ARROW, frame_id, (arm, LINE_WIDTH_ARMS * arm,
                                                  LINE_WIDTH_ARMS * arm), HEADING_COLOR)
    markers = [body, arms, heading]
    diameter = 2 * ROTOR_RADIUS_ARMS * arm
    for i, (position, direction) in enumerate(zip(params.rotor_positions,
                                                  params.rotor_directions)):
        rgba = CLOCKWISE_COLOR if direction > 0 else COUNTER_CLOCKWISE_COLOR
        disc = _marker(3 + i, Marker.CYLINDER, frame_id,
                       (diameter, diameter, DISC_THICKNESS_ARMS * arm), rgba)
        disc.pose.position = Point(x=float(position[0]), y=float(position[1]),
                                   z=float(position[2]))
        label = _marker(7 + i, Marker.TEXT_VIEW_FACING, frame_id,
                        (0, 0, LABEL_HEIGHT_ARMS * arm), (1.0, 1.0, 1.0, 1.0))
        label.text = str(i + 1)
        label.pose.position = Point(x=float(position[0]), y=float(position[1]),
                                    z=float(position[2]) + DISC_THICKNESS_ARMS * arm)
        markers += [disc, label]
    return MarkerArray(markers=markers)


def reference_marker(params: VehicleParams, frame_id: str = names.MAP_FRAME) -> Marker:
    """A sphere for the reference position (filled in per message by fill_reference_marker)."""
    diameter = REFERENCE_DIAMETER_ARMS * params.arm_length
    marker = _marker(0, Marker.SPHERE, frame_id, (diameter, diameter, diameter),
                     REFERENCE_COLOR)
    marker.ns = 'reference'
    marker.frame_locked = False
    return marker


def fill_reference_marker(marker: Marker, position, stamp_ns: int) -> None:
    set_stamp(marker.header.stamp, stamp_ns)
    p = marker.pose.position
    p.x, p.y, p.z = (float(v) for v in position)


class VehicleScene:
    """The simulator's share of the scene: /tf, /tf_static, /vehicle_marker and /flown_path.

    update(stamp_ns, state, copy) after each published /odom; `state` is the 13 floats of the
    rigid body (position, world velocity, quaternion x y z w, body rates), as fill_odometry takes
    them; `copy`: whether `view_copies` (quad_common.view_copies.ViewCopies, the node's copies for
    viewers) copies this step, which then copies its /tf too (/_view/tf).
    """

    def __init__(self, node, params: VehicleParams, tf_rate_hz: float, path_rate_hz: float,
                 path_publish_rate_hz: float, path_duration_s: float, view_copies=None):
        self._tf_due = Decimator(tf_rate_hz)
        self._path_due = Decimator(path_rate_hz)
        self._path_publish_due = Decimator(path_publish_rate_hz)
        self._tf_pub = node.create_publisher(TFMessage, names.TF, TF)
        self._view_copies = view_copies
        if view_copies is not None:
            view_copies.add_stream(names.TF, TFMessage)
        self._path_pub = node.create_publisher(Path, names.FLOWN_PATH, LATCHED)
        node.create_publisher(TFMessage, names.TF_STATIC, TF_STATIC).publish(
            static_transforms(params))
        node.create_publisher(MarkerArray, names.VEHICLE_MARKER, LATCHED).publish(
            vehicle_markers(params))
        self._transform = transform(names.MAP_FRAME, names.BASE_FRAME)
        self._tf_msg = TFMessage(transforms=[self._transform])
        self._path = Path()
        self._path.header.frame_id = names.MAP_FRAME
        length = max(1, math.ceil(path_duration_s * path_rate_hz)) if path_rate_hz > 0 else 1
        self._poses = collections.deque(maxlen=length)
        self._path_changed = False

    def update(self, stamp_ns: int, state, copy: bool = False) -> None:
        if self._tf_due.due(stamp_ns):
            set_stamp(self._transform.header.stamp, stamp_ns)
            fill_transform(self._transform, state[0:3], state[6:10])
            self._tf_pub.publish(self._tf_msg)
            if copy and self._view_copies is not None:
                self._view_copies.publish(names.TF, self._tf_msg)
        if self._path_due.due(stamp_ns):
            self._poses.append(self._pose(stamp_ns, state))
            self._path_changed = True
        if self._path_changed and self._path_publish_due.due(stamp_ns):
            set_stamp(self._path.header.stamp, stamp_ns)
            self._path.poses = list(self._poses)
            self._path_pub.publish(self._path)
            self._path_changed = False

    @staticmethod
    def _pose(stamp_ns: int, state) -> PoseStamped:
        pose = PoseStamped()
        pose.header.frame_id = names.MAP_FRAME
        set_stamp(pose.header.stamp, stamp_ns)
        p, q = pose.pose.position, pose.pose.orientation
        p.x, p.y, p.z = (float(v) for v in state[0:3])
        q.x, q.y, q.z, q.w = (float(v) for v in state[6:10])
        return pose


class ReferenceMarkerPublisher:
    """The controller's share: /reference_marker, decimated to `rate_hz` of sim time."""

    def __init__(self, node, params: VehicleParams, rate_hz: float,
                 frame_id: str = names.MAP_FRAME):
        self._due = Decimator(rate_hz)
        self._marker = reference_marker(params, frame_id)
        self._pub = node.create_publisher(Marker, names.REFERENCE_MARKER, STREAM) \
            if self._due.enabled else None

    def update(self, stamp_ns: int, position) -> None:
        if self._due.due(stamp_ns):
            fill_reference_marker(self._marker, position, stamp_ns)
            self._pub.publish(self._marker)
