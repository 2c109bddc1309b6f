"""`quad-bag`: inspect and replay rosbag2 bags (what `ros2 bag info|play` do).

    quad-bag info BAG
    quad-bag play BAG [--rate R] [--topics T ...] [--wait-s S]

`play` republishes the recorded bytes with the recorded timing (scaled by --rate) and the QoS the
recorded publishers offered, so a recorded flight replays into RViz, Foxglove or the nodes.
"""
import dataclasses
import pathlib
import sys
import time

import yaml
from rosbags.rosbag2 import Reader, ReaderError

from quad_bringup.graph import publisher_qos
from quad_bringup.messages import MessageTypeError, message_class
from quad_common.cli import ArgumentParser, UsageError, bad_input
from quad_common.stamps import NANOSECONDS_PER_SECOND


class BagError(ValueError):
    """A bag that cannot be read, or a request that does not fit it."""


@dataclasses.dataclass(frozen=True)
class TopicSummary:
    name: str
    type_name: str
    count: int
    serialization_format: str


@dataclasses.dataclass(frozen=True)
class BagSummary:
    """What `info` reports, from metadata.yaml. Times in ns of the bag's clock (sim time for
    sim-time recordings)."""

    path: pathlib.Path
    storage: str
    size_bytes: int
    start_ns: int
    duration_ns: int
    message_count: int
    topics: tuple

    @property
    def end_ns(self) -> int:
        """Time of the last message."""
        return self.start_ns + self.duration_ns


def open_bag(path) -> Reader:
    """An opened rosbags Reader, or BagError naming the path."""
    path = pathlib.Path(path)
    if not (path / 'metadata.yaml').exists():
        raise BagError(f'{path}: not a rosbag2 bag (no metadata.yaml; a bag being recorded '
                       'exists only once the recorder closed it)')
    reader = Reader(path)
    try:
        reader.open()
    except ReaderError as error:
        raise BagError(f'{path}: cannot read the bag: {error}') from None
    return reader


def summarize(path) -> BagSummary:
    reader = open_bag(path)
    try:
        topics = tuple(sorted(
            (TopicSummary(name, info.msgtype, info.msgcount,
                          info.connections[0].ext.serialization_format)
             for name, info in reader.topics.items()), key=lambda t: t.name))
        metadata = yaml.safe_load((pathlib.Path(path) / 'metadata.yaml').read_text())
        information = metadata['rosbag2_bagfile_information']
        files = [pathlib.Path(path) / name for name in information['relative_file_paths']]
        return BagSummary(pathlib.Path(path), information['storage_identifier'],
                          sum(f.stat().st_size for f in files if f.exists()),
                          information['starting_time']['nanoseconds_since_epoch'],
                          information['duration']['nanoseconds'], reader.message_count, topics)
    finally:
        reader.close()


def _seconds_text(nanoseconds: int) -> str:
    seconds, remainder = divmod(nanoseconds, NANOSECONDS_PER_SECOND)
    return f'{seconds}.{remainder:09d}'


def format_summary(summary: BagSummary) -> str:
    """The text of `ros2 bag info`."""
    lines = [
        f'Files:             {summary.path}',
        f'Bag size:          {summary.size_bytes / 1024:.1f} KiB',
        f'Storage id:        {summary.storage}',
        f'Duration:          {_seconds_text(summary.duration_ns)}s',
        f'Start:             {_seconds_text(summary.start_ns)}',
        f'End:               {_seconds_text(summary.end_ns)}',
        f'Messages:          {summary.message_count}',
        'Topic information:',
    ]
    width = max((len(t.name) for t in summary.topics), default=0)
    for topic in summary.topics:
        lines.append(f'  Topic: {topic.name:<{width}} | Type: {topic.type_name} | '
                     f'Count: {topic.count} | Serialization Format: {topic.serialization_format}')
    return '\n'.join(lines)


def play(path, rate: float = 1.0, topics=None, wait_s: float = 1.0, context=None,
         should_stop=lambda: False) -> int:
    """Republish a bag; returns the number of messages published.

    wait_s   wall time given to discovery before the first message, so that subscribers which
             are already running match the new publishers (ros2 bag play --delay)
    """
    import rclpy
    if not rate > 0:
        raise BagError(f'--rate must be > 0, got {rate}')
    reader = open_bag(path)
    try:
        connections = [c for c in reader.connections if topics is None or c.topic in topics]
        missing = set(topics or ()) - {c.topic for c in connections}
        if missing:
            raise BagError(f'{path}: no topic(s) {", ".join(sorted(missing))} in the bag')
        node = rclpy.create_node('quad_bag_player', context=context)
        try:
            publishers = {}
            for connection in connections:
                try:
                    cls = message_class(connection.msgtype)
                except MessageTypeError as error:
                    raise BagError(f'{connection.topic}: {error}') from None
                publishers[connection.id] = node.create_publisher(
                    cls, connection.topic,
                    publisher_qos(connection.ext.offered_qos_profiles))
            time.sleep(wait_s)
            return _replay(reader, connections, publishers, rate, should_stop)
        finally:
            node.destroy_node()
    finally:
        reader.close()


def _replay(reader, connections, publishers, rate, should_stop) -> int:
    published = 0
    wall_start = time.monotonic()
    bag_start = None
    for connection, stamp, data in reader.messages(connections=connections):
        if should_stop():
            break
        bag_start = stamp if bag_start is None else bag_start
        delay = wall_start + (stamp - bag_start) * 1e-9 / rate - time.monotonic()
        if delay > 0:
            time.sleep(delay)
        publishers[connection.id].publish(data)
        published += 1
    return published


def main(argv=None) -> int:
    parser = ArgumentParser(prog='quad-bag', description=__doc__.splitlines()[0])
    commands = parser.add_subparsers(dest='command', required=True)
    info = commands.add_parser('info', help='topics, types, counts and duration of a bag')
    info.add_argument('bag')
    player = commands.add_parser('play', help='republish a bag with its timing and QoS')
    player.add_argument('bag')
    player.add_argument('--rate', type=float, default=1.0, help='playback speed factor')
    player.add_argument('--topics', nargs='+', help='play only these topics')
    player.add_argument('--wait-s', type=float, default=1.0,
                        help='[s] discovery time before the first message')
    try:
        args = parser.parse_args(sys.argv[1:] if argv is None else argv)
        if args.command == 'info':
            print(format_summary(summarize(args.bag)))
            return 0
        return _play_main(args)
    except (UsageError, BagError) as error:
        return bad_input('quad-bag', error)


def _play_main(args) -> int:
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    from quad_common.ros_env import configure_ros_environment
    configure_ros_environment()
    # Ctrl-C stops the replay between messages instead of tearing the context down mid-publish.
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    try:
        count = play(args.bag, args.rate, args.topics, args.wait_s)
    except KeyboardInterrupt:
        count = None
    finally:
        rclpy.try_shutdown()
    if count is not None:
        print(f'quad-bag: published {count} messages', file=sys.stderr)
    return 0


if __name__ == '__main__':
    sys.exit(main())
