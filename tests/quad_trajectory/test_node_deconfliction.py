"""One quad_trajectory node deconflicting a swarm on a private Context: the vehicles' first paths
wait until every vehicle has one, then all start together on trajectories that keep the
separation; a later path (a new goal, or a block that appeared) replans its vehicle from its
switch time, and the other vehicle's reference is not touched."""
import numpy as np
import pytest
from rclpy.parameter import Parameter

from quad_common import names
from quad_common.qos import STREAM
from quad_common.stamp_messages import nanoseconds_to_stamp
from quad_common.stamps import stamp_to_nanoseconds
from quad_common.trajectories import trajectory_from_msg
from quad_common.world_updates import world_update_to_msg
from quad_deconfliction.motion import Motion
from quad_deconfliction.separation_check import check_separation
from quad_msgs.msg import TrajectoryStatus
from quad_msgs.msg import WorldUpdate as WorldUpdateMsg
from quad_trajectory.node import TrajectoryNode
from tests.quad_trajectory.test_node import path_msg
from quad_world.collision import first_collision
from quad_world.updates import WorldUpdate as WorldUpdateCore
from quad_world.world import Block
from tests.quad_trajectory.test_node_swarm import VEHICLES, Planner

pytestmark = pytest.mark.ros
# cf1 and cf2 swap ends along the free x = 4.6 side of the fixture world, high up: head on.
NORTH, SOUTH = (4.6, 0.6, 4.0), (4.6, 4.4, 4.0)


def motion_of(messages) -> Motion:
    return Motion(tuple((stamp_to_nanoseconds(m.header.stamp) * 1e-9, trajectory_from_msg(m))
                        for m in messages))


def test_first_paths_are_planned_together_and_a_replan_keeps_the_other(
        ros_context, ros_executor):
    planner = Planner(ros_context, ros_executor)
    node = TrajectoryNode(context=ros_context, parameter_overrides=[
        Parameter('vehicles', value=list(VEHICLES))])
    ros_executor.add_node(node)
    planner.wait(lambda: node.occupancy_map is not None and all(
        planner.statuses[v] and planner.paths[v].get_subscription_count() for v in VEHICLES))
    planner.paths['cf1'].publish(path_msg([NORTH, SOUTH]))
    planner.wait(lambda: len(node.swarm.first) == 1)
    assert not planner.trajectories['cf1']  # kept until cf2's first path has come
    answer = planner.send('cf2', path_msg([SOUTH, NORTH]))
    assert answer.state == TrajectoryStatus.SUCCEEDED, answer.message
    planner.wait(lambda: planner.trajectories['cf1'] and planner.trajectories['cf2'])
    first = {v: planner.trajectories[v][-1] for v in VEHICLES}
    assert len({stamp_to_nanoseconds(m.header.stamp) for m in first.values()}) == 1
    motions = {v: motion_of([m]) for v, m in first.items()}
    for vehicle, (start, goal) in {'cf1': (NORTH, SOUTH), 'cf2': (SOUTH, NORTH)}.items():
        # The deconfliction keeps the exact start and goal (its smoother's end constraints).
        np.testing.assert_allclose(motions[vehicle].start_point, start, atol=1e-9)
        np.testing.assert_allclose(motions[vehicle].end_point, goal, atol=1e-9)
    assert check_separation(motions.values()).separated
    assert 'closest approach cf1-cf2' in planner.statuses['cf1'][-1].message

    # cf1 turns back half way: replanned from its reference then, against cf2 in force.
    cf1 = motions['cf1']
    switch_s = cf1.start_time + 0.5 * (cf1.end_time - cf1.start_time)
    turn = path_msg([cf1.positions(switch_s)[0], (4.6, 1.0, 4.5)])
    turn.header.stamp = nanoseconds_to_stamp(round(switch_s * 1e9))
    replan = planner.send('cf1', turn)
    assert replan.state == TrajectoryStatus.SUCCEEDED, replan.message
    planner.wait(lambda: len(planner.trajectories['cf1']) == 2)
    again = motion_of(planner.trajectories['cf1'])
    # Its reference is continuous at the switch (no jump) ...
    np.testing.assert_allclose(again.derivatives_at(switch_s + 1e-9, 1),
                               cf1.derivatives_at(switch_s + 1e-9, 1), atol=1e-6)
    np.testing.assert_allclose(again.end_point, (4.6, 1.0, 4.5), atol=1e-9)
    # ... cf2's is untouched, and the two stay separated.
    assert planner.trajectories['cf2'] == [first['cf2']]
    assert check_separation([again, motions['cf2']]).separated


def test_a_block_in_one_path_replans_it_on_the_changed_map(ros_context, ros_executor):
    planner = Planner(ros_context, ros_executor)
    updates = planner.node.create_publisher(WorldUpdateMsg, names.WORLD_UPDATES, STREAM)
    node = TrajectoryNode(context=ros_context, parameter_overrides=[
        Parameter('vehicles', value=list(VEHICLES))])
    ros_executor.add_node(node)
    planner.wait(lambda: node.occupancy_map is not None and all(
        planner.statuses[v] and planner.paths[v].get_subscription_count() for v in VEHICLES)
        and updates.get_subscription_count())
    planner.paths['cf1'].publish(path_msg([NORTH, SOUTH]))
    planner.wait(lambda: len(node.swarm.first) == 1)
    planner.send('cf2', path_msg([SOUTH, NORTH]))
    planner.wait(lambda: planner.trajectories['cf1'] and planner.trajectories['cf2'])
    cf1 = motion_of(planner.trajectories['cf1'])
    # A crate appears on the corridor's axis, two thirds of the way along cf1's line.
    crate = Block([4.5, 4.7, 3.0, 3.2, 3.9, 4.1], name='crate')
    updates.publish(world_update_to_msg(WorldUpdateCore(node.get_clock().now().nanoseconds,
                                                        add_blocks=(crate,))))
    planner.wait(lambda: node.map_version == 1)
    assert first_collision(cf1.pieces[0][1], node.occupancy_map, 0.25) is not None
    switch_s = cf1.start_time + 0.25 * (cf1.end_time - cf1.start_time)
    around = path_msg([cf1.positions(switch_s)[0], SOUTH])
    around.header.stamp = nanoseconds_to_stamp(round(switch_s * 1e9))
    replan = planner.send('cf1', around)
    assert replan.state == TrajectoryStatus.SUCCEEDED, replan.message
    planner.wait(lambda: len(planner.trajectories['cf1']) == 2)
    new = trajectory_from_msg(planner.trajectories['cf1'][-1])
    assert first_collision(new, node.occupancy_map, 0.25) is None
    np.testing.assert_allclose(new.evaluate(new.duration)[:3], SOUTH, atol=1e-9)
    cf2 = motion_of(planner.trajectories['cf2'])
    assert check_separation([motion_of(planner.trajectories['cf1']), cf2]).separated


def test_deconfliction_needs_the_map_check(ros_context):
    with pytest.raises(Exception, match='deconfliction plans on'):
        TrajectoryNode(context=ros_context, parameter_overrides=[
            Parameter('vehicles', value=list(VEHICLES)),
            Parameter('collision_check', value=False)])
