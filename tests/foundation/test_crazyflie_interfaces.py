"""crazyflie_interfaces, built by `make setup` like quad_msgs, is Crazyswarm2's: its .msg and
.srv files are Crazyswarm2's byte for byte (their git blob hashes are those of IMRCLab/crazyswarm2
at f6154e2d51791a41e6f320c1ee166f782be02a20), and the RIHS01 type hashes rosidl generated from
them are the ones Crazyswarm2's build gives, so that crazyflie_py and Crazyswarm2's tools match
the server's topics and services. The expected hashes were computed by rosidl (this package's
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
UPSTREAM_BLOBS = {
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
# rosidl's type hashes of those files (rosidl_generator_type_description, Jazzy)
EXPECTED_HASHES = {
    'crazyflie_interfaces/msg/ConnectionStatistics':
        'RIHS01_29b3b2c80a10d552237a81669ea88618ceda3850cc6843a071a9099af0e6b8e0',
    'crazyflie_interfaces/msg/ConnectionStatisticsArray':
        'RIHS01_7c4b095fd423926cb6ad69a34d1c7e65d02acab0f1197ae4c58e58cec52c3de9',
    'crazyflie_interfaces/msg/FullState':
        'RIHS01_bd2e17994c6bec891c6ea8232010a47ecd291bc282ef452814229fd9297ba56f',
    'crazyflie_interfaces/msg/Hover':
        'RIHS01_25174c75e2d9b9cce22d06151519f4797623067832701966ff555b861546db7b',
    'crazyflie_interfaces/msg/LogBlock':
        'RIHS01_c13e8522d97e4693ffe5fad63a54c779f38e4c7713f797aed29aaeef56b9f4a5',
    'crazyflie_interfaces/msg/LogDataGeneric':
        'RIHS01_c384b5eed47a721c171818ebf0619ac2681eb5949b020a344247a16ab02a63e7',
    'crazyflie_interfaces/msg/Position':
        'RIHS01_a4bf0f7d2b21c142b07ce860e4d2192ad831125c65aee6f12fad6f628b329e55',
    'crazyflie_interfaces/msg/Status':
        'RIHS01_ff5d15767a9840ce663a6d80e7e9eb187929cb7e0ce597f9eaead0402c3f44b9',
    'crazyflie_interfaces/msg/TrajectoryPolynomialPiece':
        'RIHS01_112b80edc3006000cdf0af680f732916bba8d8a01683cb0a10d7340f1e56bc4f',
    'crazyflie_interfaces/msg/VelocityWorld':
        'RIHS01_ebebec5ff9c1ef4fb392cb9fbce07379caa34dc6b4644a5b89e20af156eb0211',
    'crazyflie_interfaces/srv/AddLogging':
        'RIHS01_69b5283fff55eb07d186ed646f23e022df1a3785ea29923962e170a5da5415db',
    'crazyflie_interfaces/srv/AddLogging_Event':
        'RIHS01_29ad21a6b80752973bfe310f0e9d87fca476e57cc2992f3f927b17cb4eb01dcc',
    'crazyflie_interfaces/srv/AddLogging_Request':
        'RIHS01_270ab6f1d2889fb592115cbb671cd2c9d3c09e58911cee97f5246b28b7623470',
    'crazyflie_interfaces/srv/AddLogging_Response':
        'RIHS01_8fd6508bfb0cef59060fcc7ec0f1a2d9cd5f655deaa0d1e0d07f44b6bd06c35b',
    'crazyflie_interfaces/srv/Arm':
        'RIHS01_febf413d9815e02c35f3bf5d5348e79139731cac23475c26c911ef22e768d88a',
    'crazyflie_interfaces/srv/Arm_Event':
        'RIHS01_963430c28fe54b17d4591fb5d233921b6c0f0124b280ff5d581ff8c2318f9a17',
    'crazyflie_interfaces/srv/Arm_Request':
        'RIHS01_9e5c831a7997ffd21fda41ec2d3bbe781fc9449eb81da8125bb5d5dbc2a23047',
    'crazyflie_interfaces/srv/Arm_Response':
        'RIHS01_d8293cf0f4122ea1ed82be8f579a9a6ce7d13f4cd0a73fe6324a3c0c7c403b50',
    'crazyflie_interfaces/srv/GoTo':
        'RIHS01_5ef2b5ac82f34a16abf356c3092a7d27006a9ab0dd0b88921c2f457ca293d9dc',
    'crazyflie_interfaces/srv/GoTo_Event':
        'RIHS01_87ec8230c3998accc3dd97861c8d676922f6edf4334c2da94157234e1d8b658d',
    'crazyflie_interfaces/srv/GoTo_Request':
        'RIHS01_6e6e7b31db5b164aeea589531b6e7762adb7f2a239fec4e48eaadf05dea8411a',
    'crazyflie_interfaces/srv/GoTo_Response':
        'RIHS01_4922dddbceecb57ba572e0173aa0d4337acd4d9579057a3e6e1b1d3efc51f20c',
    'crazyflie_interfaces/srv/Land':
        'RIHS01_4e9791ea19b8d15570029738e86cccc3825f87b6e60854be62d8d38a9875b208',
    'crazyflie_interfaces/srv/Land_Event':
        'RIHS01_bc70ecd9fada031c3c27f9425ed3d1e87075e6b84384e50db2bec00af3286350',
    'crazyflie_interfaces/srv/Land_Request':
        'RIHS01_fb3a031f3ed00f8b0dc357ebc39166c1de4070c427e062e660648f1d5bbc1a4d',
    'crazyflie_interfaces/srv/Land_Response':
        'RIHS01_c66a78a7efdcdfe07486db3a5696f0730881dee57e8f0010c6737c0d2d2f5d79',
    'crazyflie_interfaces/srv/NotifySetpointsStop':
        'RIHS01_3bc115f23a897d7733ea1f5a99ffb482466dacb693835f854d51ded802503e83',
    'crazyflie_interfaces/srv/NotifySetpointsStop_Event':
        'RIHS01_ab4c98ea62ae5f1772fd6aee555c10aaf1011ee17ddd8f9585fd528b5c9fb0a0',
    'crazyflie_interfaces/srv/NotifySetpointsStop_Request':
        'RIHS01_780046aaa33d445a65fd0ccb4862ba150e702b0c95db3948f4851362a0b27c9b',
    'crazyflie_interfaces/srv/NotifySetpointsStop_Response':
        'RIHS01_8eddcd7a1e56e518d37d5036fcc27a9e7fe5b9b950e59d19c38f20f2411e78d4',
    'crazyflie_interfaces/srv/RemoveLogging':
        'RIHS01_2573e1b099ce330f9875729128b72ba9296dab5b0b337d5844e2c22a0715b74d',
    'crazyflie_interfaces/srv/RemoveLogging_Event':
        'RIHS01_8ca674018493ff95a5e625a39dc57ba6f1863e8f445b7222863d606a6fe580b2',
    'crazyflie_interfaces/srv/RemoveLogging_Request':
        'RIHS01_85ac1c7c55d168d9eb0c1f7d3cb02424cbba9e21f9e694cd2e4d0198ed90d040',
    'crazyflie_interfaces/srv/RemoveLogging_Response':
        'RIHS01_cc7108ac8e7bd045cfcd1844dcc88ac7765ab355bb64a587992a0726360b41d2',
    'crazyflie_interfaces/srv/SetGroupMask':
        'RIHS01_3b3f35b96bad3a166ca293387a6df12e35f070da6afd472e9c0ca81ead6a9bac',
    'crazyflie_interfaces/srv/SetGroupMask_Event':
        'RIHS01_60030d1a17e2c28c854a434147280ebfcf558f5abe58c4caebb28f3b0918c074',
    'crazyflie_interfaces/srv/SetGroupMask_Request':
        'RIHS01_666261ad74c434ae92c8be54910aa2a1f9af435ac33a8f5fb18b0380ef71065a',
    'crazyflie_interfaces/srv/SetGroupMask_Response':
        'RIHS01_83adc8624d6bdfcd7f6a77dea2d301fd87090b8c2ab39cbdbffe4da58d5a538e',
    'crazyflie_interfaces/srv/StartTrajectory':
        'RIHS01_34dd2282618c276f18fffcfcea689a966f2f78626b5d025c32218ca55c8345f7',
    'crazyflie_interfaces/srv/StartTrajectory_Event':
        'RIHS01_07fe124882517ab96fd00a0214a9052069e94faf95b3a8606136036409f5bb2a',
    'crazyflie_interfaces/srv/StartTrajectory_Request':
        'RIHS01_6bda6b9c89125d3b3183d8c83ad4c11142e85d68f9dc37a6fc4c047153051e4c',
    'crazyflie_interfaces/srv/StartTrajectory_Response':
        'RIHS01_969604b71a1b5802f2975b097738549c44df73f5ac81f29b72be9b0f5d426a3c',
    'crazyflie_interfaces/srv/Stop':
        'RIHS01_c0bcbef650f618dc097665b0fb7aead829d8c91d579e4713a15f9592f69a54b0',
    'crazyflie_interfaces/srv/Stop_Event':
        'RIHS01_1a2da66daae2615f2e12ad9f88bd96abb593b4677976e75469fc6baf563b170a',
    'crazyflie_interfaces/srv/Stop_Request':
        'RIHS01_8ab0f8a177dcc7b7833b9c49acef8769b61023d3cc04cb332c435b6cb4c8d9e2',
    'crazyflie_interfaces/srv/Stop_Response':
        'RIHS01_27b1f6b3f7fac5dfa1e8e243320967c81fc959169b01f88fbd10ecaed3a7cb0b',
    'crazyflie_interfaces/srv/Takeoff':
        'RIHS01_c993cbf6ab9f668c9b3f85bf401956a80de5db48243ceedd5e25fdda027cb714',
    'crazyflie_interfaces/srv/Takeoff_Event':
        'RIHS01_4b0475f7475e3c9a5bc74086ec701c21fbab51b4eb2cde3e2061682d4aa7c9eb',
    'crazyflie_interfaces/srv/Takeoff_Request':
        'RIHS01_fce32e8c994d5a2b29cb07591561bff18e528955bc447584a9b66b1c849b2a2b',
    'crazyflie_interfaces/srv/Takeoff_Response':
        'RIHS01_6e96f948b181f3199f9071f3dfee82df8b3691889a15d435b04c03b9371cb387',
    'crazyflie_interfaces/srv/UpdateParams':
        'RIHS01_6e703b9483653e4ea26a24f1d7a02af8138894cdca90ad209597c86ea34be9b1',
    'crazyflie_interfaces/srv/UpdateParams_Event':
        'RIHS01_f4986e3a1e324600fffe355a75855ec6752fbe6f27d1d542f28381d05cec51e5',
    'crazyflie_interfaces/srv/UpdateParams_Request':
        'RIHS01_7827df074c257a23a1581fe949f64854ed8e18e28be90495e17dabcd1a6c9b3d',
    'crazyflie_interfaces/srv/UpdateParams_Response':
        'RIHS01_4f6e3dc5bded65a4059a465e7c74f2583d4d7189d095fa86e4ebd43762c9425b',
    'crazyflie_interfaces/srv/UploadTrajectory':
        'RIHS01_f9b4bccd8481713cd55a3d6f3869ce54f88d22cef0e6bedf9f0c2b216af0028e',
    'crazyflie_interfaces/srv/UploadTrajectory_Event':
        'RIHS01_d2cd6a9c1ed99971eb60d36e7ed4d5b7a0b26815055f1739923fe41eed9d1b4e',
    'crazyflie_interfaces/srv/UploadTrajectory_Request':
        'RIHS01_d1232a8b4f07afa8e155996ee4c4a0652e611beb34fec98c1534f1e1f9756799',
    'crazyflie_interfaces/srv/UploadTrajectory_Response':
        'RIHS01_d5e8b34a58ccc3f1b3ab9c5c6c95a8c25cdaf1773e4ce5d2b6c05428c42d14ec',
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
    assert files == UPSTREAM_BLOBS


def test_the_built_type_hashes_are_crazyswarm2s():
    # every message, service, and each service's request, response and event
    built = {}
    for type_name in EXPECTED_HASHES:
        _, kind, name = type_name.split('/')
        for part in ('_Request', '_Response', '_Event'):
            name = name.removesuffix(part)  # in the service's description
        description = json.loads(installed(f'{kind}/{name}.json').read_text())
        built[type_name] = {h['type_name']: h['hash_string']
                            for h in description['type_hashes']}[type_name]
    assert built == EXPECTED_HASHES


def test_rosbags_computes_the_same_message_hashes_from_the_definitions():
    from quad_tools import bagtypes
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
