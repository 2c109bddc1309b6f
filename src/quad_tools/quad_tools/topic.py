"""`quad-topic`: the `ros2 topic` commands a user of a ROS 2 graph needs, with the same type names
(geometry_msgs/msg/PoseStamped) and the same YAML message syntax.

    quad-topic list [-t] [--include-hidden-topics]
    quad-topic echo TOPIC [TYPE] [--once] [--timeout S]
    quad-topic hz TOPIC [--window N] [--duration S]
    quad-topic pub TOPIC TYPE [VALUES] [--once | --times N] [--rate HZ] [-w N]

Example, send a goal to a running graph:
    quad-topic pub --once /goal_pose geometry_msgs/msg/PoseStamped \\
        '{header: {frame_id: map}, pose: {position: {x: 4.0, y: 4.0, z: 2.0}}}'
"""
import argparse
import contextlib
import math
import statistics
import sys
import time

from quad_common.cli import ArgumentParser, UsageError, bad_input
from quad_tools.graph import is_hidden, subscription_qos, topic_types, wait_for_publishers
from quad_tools.messages import (MessageFieldError, MessageTypeError, canonical_type_name,
                                 message_class, message_from_yaml, message_to_yaml)

# [s] `list` listens for discovery (no ros2 daemon keeps a graph cache here) until another node
# has shown up and nothing new for DISCOVERY_SETTLE_S, and at least DISCOVERY_MIN_S; at most
# --spin-time (an empty graph waits that long).
DISCOVERY_MIN_S = 1.5
DISCOVERY_SETTLE_S = 1.0
# [s] the longest `pub` keeps its publisher alive after the last message so that reliable delivery
# ends: it returns as soon as every matched reader has acknowledged it (a loaded machine can take
# several seconds when a lock-step flight keeps every core busy; a writer destroyed before that
# loses the message).
DEFAULT_KEEP_ALIVE_S = 10.0
# [s] after the wanted subscriptions matched, `pub` waits until no new one has matched and no new
# node appeared for this long, and until every subscription the graph lists has matched:
# discovery matches the subscribers of a graph one participant at a time (measured here: up to
# 0.63 s between a recorder's match and the planner's), and a message published to the first of
# them only would never reach the others.
MATCH_SETTLE_S = 1.0
# ... and, when the first match took longer than MATCH_SETTLE_S / DISCOVERY_SPREAD, this many
# times as long as it took: how slowly the first subscriber was discovered says how far behind
# the others may be.
DISCOVERY_SPREAD = 2.0
# [s] ... and never less than this from the start: Fast DDS announces a new participant five
# times in its first 0.5 s, then every 3 s. A participant that missed the first burst learns of
# the new one, and matches its writer, only at the next announcement. A writer that had matched
# a reader whose side had not matched it yet lost the message (measured: the planner missed a
# goal that the recorder beside it received, in a graph flying in real time).
DISCOVERY_ROUND_S = 3.5


class TopicToolError(ValueError):
    """A request the tool cannot serve: unknown topic or type, bad values, timeout."""


@contextlib.contextmanager
def ros_session(name: str):
    """(node, executor) on a fresh default context, shut down on exit."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    from quad_common.ros_env import configure_ros_environment
    configure_ros_environment()
    rclpy.init()
    node = rclpy.create_node(name)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    try:
        yield node, executor
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()


def spin_for(executor, seconds: float) -> None:
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        executor.spin_once(timeout_sec=min(0.05, max(deadline - time.monotonic(), 0.0)))


def discovered_topics(node, executor, max_wait_s: float) -> dict:
    """Topic -> type once discovery has settled (no new topic for DISCOVERY_SETTLE_S)."""
    start = time.monotonic()
    known, quiet_since = {}, start
    while time.monotonic() < start + max_wait_s:
        spin_for(executor, 0.1)
        current = topic_types(node)
        now = time.monotonic()
        others = len(node.get_node_names_and_namespaces()) > 1
        if current != known or not others:
            known, quiet_since = current, now
        elif now - quiet_since >= DISCOVERY_SETTLE_S and now - start >= DISCOVERY_MIN_S:
            break
    return known


def command_list(args) -> int:
    with ros_session('quad_topic_list') as (node, executor):
        for name, type_name in sorted(discovered_topics(node, executor, args.spin_time).items()):
            if args.include_hidden_topics or not is_hidden(name):
                print(f'{name} [{type_name}]' if args.show_types else name)
    return 0


def _subscription_type_and_qos(node, executor, topic, type_name, timeout_s):
    publishers = wait_for_publishers(node, executor, topic, timeout_s)
    if type_name is None:
        if not publishers:
            raise TopicToolError(f'no publisher of {topic} appeared within {timeout_s:g} s; '
                                 'give the type to wait for one')
        type_name = publishers[0].topic_type
    return message_class(type_name), subscription_qos(p.qos_profile for p in publishers)


def command_echo(args) -> int:
    with ros_session('quad_topic_echo') as (node, executor):
        cls, qos = _subscription_type_and_qos(node, executor, args.topic, args.type, args.timeout)
        received = []

        def show(msg):
            received.append(msg)
            print(message_to_yaml(msg) + '---', flush=True)

        node.create_subscription(cls, args.topic, show, qos)
        deadline = time.monotonic() + args.timeout if args.once else math.inf
        while not (args.once and received):
            if time.monotonic() > deadline:
                raise TopicToolError(f'no message on {args.topic} within {args.timeout:g} s')
            executor.spin_once(timeout_sec=0.1)
    return 0


def rate_statistics(arrivals) -> tuple:
    """(rate [Hz], min, max, std dev of the periods [s]) of arrival times [s]."""
    periods = [b - a for a, b in zip(arrivals, arrivals[1:])]
    mean = sum(periods) / len(periods)
    deviation = statistics.pstdev(periods) if len(periods) > 1 else 0.0
    return 1.0 / mean if mean > 0 else math.inf, min(periods), max(periods), deviation


def command_hz(args) -> int:
    with ros_session('quad_topic_hz') as (node, executor):
        cls, qos = _subscription_type_and_qos(node, executor, args.topic, args.type, args.timeout)
        arrivals = []
        node.create_subscription(cls, args.topic, lambda _: arrivals.append(time.monotonic()),
                                 qos, raw=True)
        end = time.monotonic() + args.duration if args.duration else math.inf
        next_report = time.monotonic() + 1.0
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
            if time.monotonic() >= next_report:
                next_report += 1.0
                del arrivals[:-args.window]
                if len(arrivals) < 2:
                    print(f'no new messages on {args.topic}', flush=True)
                    continue
                rate, low, high, deviation = rate_statistics(arrivals)
                print(f'average rate: {rate:.3f}\n\tmin: {low:.6f}s max: {high:.6f}s '
                      f'std dev: {deviation:.5f}s window: {len(arrivals)}', flush=True)
    return 0


def _publisher_qos(args):
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    return QoSProfile(
        depth=args.qos_depth,
        reliability=ReliabilityPolicy.BEST_EFFORT if args.qos_reliability == 'best_effort'
        else ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if args.qos_durability == 'transient_local'
        else DurabilityPolicy.VOLATILE)


def command_pub(args) -> int:
    if not args.rate > 0:
        raise TopicToolError(f'--rate must be > 0, got {args.rate}')
    times = 1 if args.once else args.times
    wait_for = args.wait_matching_subscriptions
    if wait_for is None:
        wait_for = 1 if times else 0
    with ros_session('quad_topic_pub') as (node, executor):
        cls = message_class(args.type)
        message_from_yaml(args.type, args.values)  # reject bad values before waiting
        publisher = node.create_publisher(cls, args.topic, _publisher_qos(args))
        _wait_for_subscriptions(node, publisher, executor, wait_for, args)
        count = 0
        while times is None or count < times:
            msg = message_from_yaml(args.type, args.values, node.get_clock().now().nanoseconds)
            print(f'publishing #{count + 1}: {msg}', flush=True)
            publisher.publish(msg)
            count += 1
            if times is None or count < times:
                spin_for(executor, 1.0 / args.rate)
        _deliver(publisher, executor, args.keep_alive)
    return 0


def _wait_for_subscriptions(node, publisher, executor, wanted: int, args) -> None:
    """Until `wanted` subscriptions matched, every one the graph lists too, neither the
    matches nor the nodes discovered changed for the settle time, and DISCOVERY_ROUND_S has
    passed (never longer than --timeout once `wanted` is reached); TopicToolError when `wanted`
    never comes."""
    start = time.monotonic()
    deadline = start + args.timeout
    seen, quiet_since = _discovered(node, publisher), start
    first_match = start if seen[0] else None
    while wanted and not (seen[0] >= wanted and seen[0] >= node.count_subscribers(args.topic)
                          and time.monotonic() - quiet_since >= _settle_s(start, first_match)
                          and time.monotonic() - start >= DISCOVERY_ROUND_S):
        if time.monotonic() > deadline:
            if seen[0] >= wanted:
                return
            raise TopicToolError(f'{wanted} matching subscription(s) on {args.topic} did '
                                 f'not appear within {args.timeout:g} s')
        spin_for(executor, 0.05)
        now_seen = _discovered(node, publisher)
        if now_seen != seen:
            seen, quiet_since = now_seen, time.monotonic()
            if first_match is None and seen[0]:
                first_match = quiet_since


def _settle_s(start: float, first_match) -> float:
    """[s] how long discovery must stay quiet: MATCH_SETTLE_S, or DISCOVERY_SPREAD times as
    long as the first match took when that was longer (a loaded machine discovers slowly and
    unevenly: measured, a planner 2 s behind a recorder at a load of 8 on 2 cores)."""
    if first_match is None:
        return MATCH_SETTLE_S
    return max(MATCH_SETTLE_S, DISCOVERY_SPREAD * (first_match - start))


def _discovered(node, publisher) -> tuple:
    """(subscriptions matched, nodes in the graph): a loaded machine discovers a graph's
    participants one at a time, so a node still arriving may bring a subscriber."""
    return publisher.get_subscription_count(), len(node.get_node_names_and_namespaces())


def _deliver(publisher, executor, keep_alive_s: float) -> None:
    """Keep the publisher until every matched reliable reader acknowledged what it sent, at most
    keep_alive_s (a best-effort one is done at once: nothing is acknowledged)."""
    from rclpy.duration import Duration
    deadline = time.monotonic() + keep_alive_s
    while time.monotonic() < deadline:
        spin_for(executor, 0.02)
        if publisher.wait_for_all_acked(Duration(nanoseconds=1_000_000)):
            return
    print(f'quad-topic: not every subscriber acknowledged within {keep_alive_s:g} s '
          '(--keep-alive): it may not have received the message', file=sys.stderr, flush=True)


def build_parser() -> ArgumentParser:
    parser = ArgumentParser(prog='quad-topic', description=__doc__.splitlines()[0],
                            formatter_class=argparse.RawDescriptionHelpFormatter,
                            epilog='\n'.join(__doc__.splitlines()[2:]))
    commands = parser.add_subparsers(dest='command', required=True)
    listing = commands.add_parser('list', help='topics of the running graph')
    listing.add_argument('-t', '--show-types', action='store_true')
    listing.add_argument('--include-hidden-topics', action='store_true',
                         help="also topics with a token starting with '_' (as ros2 topic list), "
                              'such as the copies for viewers /_view/...')
    listing.add_argument('--spin-time', type=float, default=5.0,
                         help='[s] longest wait for discovery to settle')
    for name, text in (('echo', 'print messages of a topic'), ('hz', 'rate of a topic')):
        sub = commands.add_parser(name, help=text)
        sub.add_argument('topic')
        sub.add_argument('type', nargs='?', help='message type (default: the publisher\'s)')
        sub.add_argument('--timeout', type=float, default=10.0,
                         help='[s] wait for a publisher (echo --once: for a message)')
        if name == 'echo':
            sub.add_argument('--once', action='store_true', help='print one message and exit')
        else:
            sub.add_argument('--window', type=int, default=10000, help='messages per estimate')
            sub.add_argument('--duration', type=float, help='[s] stop after this long')
    pub = commands.add_parser('pub', help='publish a message given in YAML')
    pub.add_argument('topic')
    pub.add_argument('type')
    pub.add_argument('values', nargs='?', default='{}', help="YAML, e.g. '{data: hello}'")
    pub.add_argument('-1', '--once', action='store_true', help='publish one message and exit')
    pub.add_argument('-t', '--times', type=int, help='publish this many messages and exit')
    pub.add_argument('-r', '--rate', type=float, default=1.0, help='[Hz] publishing rate')
    pub.add_argument('-w', '--wait-matching-subscriptions', type=int,
                     help='wait for this many subscriptions (default 1 with --once/--times)')
    pub.add_argument('--timeout', type=float, default=30.0,
                     help='[s] longest wait for matching subscriptions')
    pub.add_argument('--keep-alive', type=float, default=DEFAULT_KEEP_ALIVE_S,
                     help='[s] longest wait for every subscriber to acknowledge the last '
                     'message')
    pub.add_argument('--qos-depth', type=int, default=1)
    pub.add_argument('--qos-reliability', choices=('reliable', 'best_effort'),
                     default='reliable')
    pub.add_argument('--qos-durability', choices=('volatile', 'transient_local'),
                     default='volatile')
    return parser


COMMANDS = {'list': command_list, 'echo': command_echo, 'hz': command_hz, 'pub': command_pub}


def main(argv=None) -> int:
    from rclpy.executors import ExternalShutdownException
    try:
        args = build_parser().parse_args(sys.argv[1:] if argv is None else argv)
        if getattr(args, 'type', None):
            args.type = canonical_type_name(args.type)
        return COMMANDS[args.command](args)
    except (UsageError, TopicToolError, MessageTypeError, MessageFieldError) as error:
        return bad_input('quad-topic', error)
    except (KeyboardInterrupt, ExternalShutdownException):
        return 0


if __name__ == '__main__':
    sys.exit(main())
