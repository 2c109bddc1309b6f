"""crazyflie_interfaces, built by `make setup` like quad_msgs, is Crazyswarm2's: its .msg and
.srv files are Crazyswarm2's byte for byte (their git blob hashes are those of IMRCLab/crazyswarm2
at f6154e2d51791a41e6f320c1ee166f782be02a20), and the RIHS01 type hashes rosidl generated from
them are the ones Crazyswarm2's build gives, so that crazyflie_py and Crazyswarm2's tools match
the server's topics and services. EXPECTED_HASHES were computed by rosidl (this package's
build) from the files whose blob hashes are checked here; rosbags computes the messages' hashes
again, independently, from the definitions."""
import hashlib
import json
import os
import pathlib
import sys

import pytest

from tests.ros_helpers import spin_until

REPOSITORY = pathlib.Path(__file__).resolve().parents[2]
PACKAGE = REPOSITORY / 'src' / 'crazyflie_interfaces'
# git ls-tree of crazyflie_interfaces at f6154e2d51791a41e6f320c1ee166f782be02a20
UPSTREAM_    'msg/ConnectionStatistics.msg': 'a28d08c1b20890e72de750d23573f9b938db0036',
    'msg/ConnectionStatisticsArray.msg': '8451db2ada1474d7559cb52ea147c26068e0462d',
    'msg/FullState.msg': '72434daf5ae0475a8438bc2ba9b9d7faeb5f4475',
    'msg/Hover.msg': 'b5b10416ae81bc25481a839aa194a8e3f2b5a969',
    'msg/LogBlock.msg': 'dbfa6c3f09ec7e12168ca0d5e75ce683c64717f5',
    'msg/LogDataGeneric.msg': '4aaa747350b27dbe9dd4163525db77a0a846f44e',
    'msg/Position.msg': '43eeea4a9e4631522672ef5aace740e2b334ad8b',
    'msg/Status.msg': '61494cc13ed33cd0cb46abf4378bcc210c0adb3a',
    'msg/TrajectoryPolynomialPiece.msg': 'ffb36b457d7ab6b99e628936a1db33dc5508bc3f',
    'msg/VelocityWorld.msg': 'f860205f0224a3ae8c452efa98905dfc46755424',
    'srv/AddLogging.srv': 'f4f962ba78ded17232dafcdd546fc4ece939dabc',
    'srv/Arm.srv': 'e659ce1fff20ca6ddd512640e615a7d24b910122',
    'srv/GoTo.srv': 'eb23a2c7a5a752cf1d2aee84696a7452e6500cd6',
    'srv/Land.srv': '927c538c0d673a84e0efd612c1631ba25cfb9953',
    'srv/NotifySetpointsStop.srv': 'c1f72ccf40de79eb9432c58ddcb5319ee0026f56',
    'srv/RemoveLogging.srv': 'a75b56b223887f0dc857c5d0ea21d985caf423a8',
    'srv/SetGroupMask.srv': '6e90ed5c52889c508e353cf80fee78f04fdbb272',
    'srv/StartTrajectory.srv': '16f0c29e4e719151c6d5110321bd1aed680349fd',
    'srv/Stop.srv': '6e90ed5c52889c508e353cf80fee78f04fdbb272',
    'srv/Takeoff.srv': '927c538c0d673a84e0efd612c1631ba25cfb9953',
    'srv/UpdateParams.srv': 'fb2eefe77bf0fd96ec8c0d59e13e0e7fbcb5bce0',
    'srv/UploadTrajectory.srv': '76ba15468dd772942552f0d0152cc4c5da1a047c', = {
    'msg/ConnectionStatistics.msg': 'a28d08c1b20890e72de750d23573f9b938db0036',
    'msg/ConnectionStatisticsArray.msg': '8451db2ada1474d7559cb52ea147c26068e0462d',
    'msg/FullState.msg': '72434daf5ae0475a8438bc2ba9b9d7faeb5f4475',
    'msg/Hover.msg': 'b5b10416ae81bc25481a839aa194a8e3f2b5a969',
    'msg/LogBlock.msg': 'dbfa6c3f09ec7e12168ca0d5e75ce683c64717f5',
    'msg/LogDataGeneric.msg': '4aaa747350b27dbe9dd4163525db77a0a846f44e',
    'msg/Position.msg': '43eeea4a9e4631522672ef5aace740e2b334ad8b',
    'msg/Status.msg': '61494cc13ed33cd0cb46abf4378bcc210c0adb3a',
    'msg/TrajectoryPolynomialPiece.msg': 'ffb36b457d7ab6b99e628936a1db33dc5508bc3f',
    'msg/VelocityWorld.msg': 'f860205f0224a3ae8c452efa98905dfc46755424',
    'srv/AddLogging.srv': 'f4f962ba78ded17232dafcdd546fc4ece939dabc',
    'srv/Arm.srv': 'e659ce1fff20ca6ddd512640e615a7d24b910122',
    'srv/GoTo.srv': 'eb23a2c7a5a752cf1d2aee84696a7452e6500cd6',
    'srv/Land.srv': '927c538c0d673a84e0efd612c1631ba25cfb9953',
    'srv/NotifySetpointsStop.srv': 'c1f72ccf40de79eb9432c58ddcb5319ee0026f56',
    'srv/RemoveLogging.srv': 'a75b56b223887f0dc857c5d0ea21d985caf423a8',
    'srv/SetGroupMask.srv': '6e90ed5c52889c508e353cf80fee78f04fdbb272',
    'srv/StartTrajectory.srv': '16f0c29e4e719151c6d5110321bd1aed680349fd',
    'srv/Stop.srv': '6e90ed5c52889c508e353cf80fee78f04fdbb272',
    'srv/Takeoff.srv': '927c538c0d673a84e0efd612c1631ba25cfb9953',
    'srv/UpdateParams.srv': 'fb2eefe77bf0fd96ec8c0d59e13e0e7fbcb5bce0',
    'srv/UploadTrajectory.srv': '76ba15468dd772942552f0d0152cc4c5da1a047c',
}
EXPECTED_HASHES = {
HASHES
}


def git_blob_hash(path: pathlib.Path) -> str:
    data = path.read_bytes()
    return hashlib.sha1(b'blob %d\0' % len(data) + data).hexdigest()


def installed(relative: str) -> pathlib.Path:
    for prefix in [*os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep), sys.prefix]:
        path = pathlib.Path(prefix) / 'share' / 'crazyflie_interfaces' / relative
        if prefix and path.exists():
            return path
    raise FileNotFoundError(f'crazyflie_interfaces/{relative} is not installed (make setup)')


def test_the_definitions_are_crazyswarm2s_byte_for_byte():
    files = {str(p.relative_to(PACKAGE)): git_blob_hash(p)
             for p in sorted([*PACKAGE.glob('msg/*.msg'), *PACKAGE.glob('srv/*.srv')])}
    assert files == UPSTREAM_    'msg/ConnectionStatistics.msg': 'a28d08c1b20890e72de750d23573f9b938db0036',
    'msg/ConnectionStatisticsArray.msg': '8451db2ada1474d7559cb52ea147c26068e0462d',
    'msg/FullState.msg': '72434daf5ae0475a8438bc2ba9b9d7faeb5f4475',
    'msg/Hover.msg': 'b5b10416ae81bc25481a839aa194a8e3f2b5a969',
    'msg/LogBlock.msg': 'dbfa6c3f09ec7e12168ca0d5e75ce683c64717f5',
    'msg/LogDataGeneric.msg': '4aaa747350b27dbe9dd4163525db77a0a846f44e',
    'msg/Position.msg': '43eeea4a9e4631522672ef5aace740e2b334ad8b',
    'msg/Status.msg': '61494cc13ed33cd0cb46abf4378bcc210c0adb3a',
    'msg/TrajectoryPolynomialPiece.msg': 'ffb36b457d7ab6b99e628936a1db33dc5508bc3f',
    'msg/VelocityWorld.msg': 'f860205f0224a3ae8c452efa98905dfc46755424',
    'srv/AddLogging.srv': 'f4f962ba78ded17232dafcdd546fc4ece939dabc',
    'srv/Arm.srv': 'e659ce1fff20ca6ddd512640e615a7d24b910122',
    'srv/GoTo.srv': 'eb23a2c7a5a752cf1d2aee84696a7452e6500cd6',
    'srv/Land.srv': '927c538c0d673a84e0efd612c1631ba25cfb9953',
    'srv/NotifySetpointsStop.srv': 'c1f72ccf40de79eb9432c58ddcb5319ee0026f56',
    'srv/RemoveLogging.srv': 'a75b56b223887f0dc857c5d0ea21d985caf423a8',
    'srv/SetGroupMask.srv': '6e90ed5c52889c508e353cf80fee78f04fdbb272',
    'srv/StartTrajectory.srv': '16f0c29e4e719151c6d5110321bd1aed680349fd',
    'srv/Stop.srv': '6e90ed5c52889c508e353cf80fee78f04fdbb272',
    'srv/Takeoff.srv': '927c538c0d673a84e0efd612c1631ba25cfb9953',
    'srv/UpdateParams.srv': 'fb2eefe77bf0fd96ec8c0d59e13e0e7fbcb5bce0',
    'srv/UploadTrajectory.srv': '76ba15468dd772942552f0d0152cc4c5da1a047c',


@pytest.mark.parametrize('type_name', sorted(EXPECTED_HASHES))
def test_the_built_type_hash_is_crazyswarm2s(type_name):
    _, kind, name = type_name.split('/')
    description = json.loads(installed(f'{kind}/{name}.json').read_text())
    generated = {h['type_name']: h['hash_string'] for h in description['type_hashes']}
    assert generated[type_name] == EXPECTED_HASHES[type_name]


def test_rosbags_computes_the_same_message_hashes_from_the_definitions():
    from quad_bringup import bagtypes
    for type_name, expected in EXPECTED_HASHES.items():
        if '/msg/' in type_name:
            assert bagtypes.type_hash(type_name) == expected, type_name


@pytest.mark.ros
def test_the_middleware_announces_crazyswarm2s_hash(ros_context, ros_executor):
    import rclpy
    from crazyflie_interfaces.msg import Status
    node = rclpy.create_node('crazyflie_hash_probe', context=ros_context)
    ros_executor.add_node(node)
    topic = f'/crazyflie_hash_probe_{os.getpid()}'
    node.create_publisher(Status, topic, 10)
    assert spin_until(ros_executor, lambda: node.get_publishers_info_by_topic(topic), 10.0)
    announced = str(node.get_publishers_info_by_topic(topic)[0].topic_type_hash)
    assert announced == EXPECTED_HASHES['crazyflie_interfaces/msg/Status']
