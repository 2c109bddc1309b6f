"""QoS profiles of the node graph (docs/architecture.md).

Latched data (maps, paths, trajectories, status) is reliable and transient-local so that late
joiners and recorders receive the last message; streams (odometry, commands) are reliable and
volatile so that lock-step never drops a step.
"""
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

LATCHED = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)

# For readers of latched topics that must see every message, not only the newest, though they
# may be starved for a while (quad-fly's monitor, benchmarks following statuses): a status or a
# trajectory can follow the one before within a millisecond (PLANNING, SUCCEEDED; a stop, then
# the plan from it), and a reader 1 deep keeps only the last it had not taken yet. Matches
# LATCHED writers; a late joiner still gets their one last message.
LATCHED_READER = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=100,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)

# depth: a reliable KEEP_LAST writer drops its oldest samples that a reader has not
# acknowledged yet once it holds `depth` of them, so the depth is how long (in messages) a
# subscriber such as a recorder may be starved of CPU before it misses any: 1000 messages are
# half a second of a 500 Hz stream at a real-time factor of 4 (about 0.7 MB of /odom).
STREAM = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1000,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)

# For subscribers that must see every message of a stream though they may fall behind for a
# while (recorders, the orchestrator's log of /odom and /reference): a KEEP_ALL reader queues
# what it has not taken yet instead of dropping the oldest.
STREAM_LOSSLESS = QoSProfile(
    history=HistoryPolicy.KEEP_ALL,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)

# tf2_ros's profiles, so that every tf listener (RViz, Foxglove, tf2_echo) matches: /tf is a
# reliable, volatile stream (DynamicBroadcasterQoS), /tf_static reliable and transient-local, 1
# deep (StaticBroadcasterQoS), which is LATCHED. Depth is each side's own and does not affect
# matching: tf2_ros's 100 is 0.25 s of 100 Hz /tf at a real-time factor of 4, and a recorder
# starved longer lost samples (measured: 4-11 per flight on a loaded machine), so the
# broadcaster keeps as many as the other streams.
TF = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=STREAM.depth,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
TF_STATIC = LATCHED

# The decimated copies of the streams for viewers (quad_common.view_copies), and the Foxglove
# bridge's readers: best effort, newest only. A viewer wants the newest sample; the writer then
# keeps none for it and waits for no acknowledgement.
VIEW = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.BEST_EFFORT,
    durability=DurabilityPolicy.VOLATILE,
)
# Heartbeats (quad_common.heartbeat): the newest beat is all a watchdog needs; best effort so
# that a slow watchdog never holds a node's writer back.
HEARTBEAT = QoSProfile(
    history=HistoryPolicy.KEEP_LAST, depth=1,
    reliability=ReliabilityPolicy.BEST_EFFORT,
    durability=DurabilityPolicy.VOLATILE)
