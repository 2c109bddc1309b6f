"""The orchestrator's monitor on a private Context: a controller refusing to fly ends the run
with the controller's reason."""
import pytest
import rclpy
from quad_msgs.msg import ControlStatus

from quad_bringup.mission.mission import build_mission
from quad_bringup.mission.monitor import FlightMonitor, Phase
from quad_common import names
from quad_common.qos import LATCHED
from tests.ros_helpers import spin_until

pytestmark = pytest.mark.ros


def test_a_controller_fault_fails_the_flight_with_its_message(
        ros_context, ros_executor, tmp_path):
    mission = build_mission(goals=[(1.0, 1.0, 1.0)], out_dir=tmp_path)
    monitor = FlightMonitor(mission, context=ros_context)
    controller = rclpy.create_node('fake_controller', context=ros_context)
    ros_executor.add_node(monitor)
    ros_executor.add_node(controller)
    publisher = controller.create_publisher(ControlStatus, names.CONTROL_STATUS, LATCHED)
    status = ControlStatus(state=ControlStatus.FAULT,
                           message='refusing to fly: vehicle mismatch: mass: 0.03 vs 0.032')
    publisher.publish(status)
    assert spin_until(ros_executor, lambda: monitor.phase is Phase.FAILED)
    assert monitor.progress.failure == ('the controller refuses to fly: refusing to fly: '
                                        'vehicle mismatch: mass: 0.03 vs 0.032')
