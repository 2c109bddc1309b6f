"""`quad-bag`: inspect and replay rosbag2 bags (what `ros2 bag info|play` do).

    quad-bag info BAG
    quad-bag play BAG [--rate R] [--topics T ...] [--wait-s S] [--clock-hz HZ]
                      [--foxglove [PORT]]

`play` republishes the recorded bytes with the recorded timing (scaled by --rate) and the QoS the
recorded publishers offered, and /clock from the bag's timeline, so a recording replays into
RViz or use_sim_time nodes; with --foxglove it also serves a Foxglove view of the bag's topics
(quad_tools.foxglove_view) and replays into it once the app is connected. A bring-up may name
its Foxglove layout for the player to show (main's `layout`).
"""
import dataclasses
import pathlib
import signal
import sys
import threading
import time

import yaml
from rosbags.rosbag2 import Reader, ReaderError

from quad_common.cli import ArgumentParser, UsageError, bad_input
from quad_common.decimation import Decimator
from quad_common.qos import STREAM as CLOCK_QOS
from quad_common.stamps import NANOSECONDS_PER_SECOND, set_stamp
from quad_tools.foxglove_view import DEFAULT_PORT, FoxgloveView, FoxgloveViewError
from quad_tools.graph import CLOCK_TOPIC, publisher_qos
from quad_tools.messages import MessageTypeError, message_class

DEFAULT_CLOCK_RATE_HZ = 100.0  # [Hz of bag time] the sim's own /clock rate (config/sim.yaml)
VIEWER_POLL_S = 0.05           # [s] how often the player looks for a Foxglove client
VIEWER_SETTLE_S = 1.0          # [s] from the first watched topic to the start of the replay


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
         should_stop=lambda: False, clock_rate_hz: float = DEFAULT_CLOCK_RATE_HZ,
         view=None, layout=None) -> int:
    """Republish a bag; returns the number of messages published.

    wait_s         wall time given to discovery before the first message, so that subscribers
                   which are already running match the new publishers (ros2 bag play --delay)
    clock_rate_hz  [Hz of bag time] /clock published from the bag's timeline (ros2 bag play
                   --clock), in place of a recorded /clock; 0: none of its own, a recorded
                   /clock is replayed as it is
    view           a quad_tools.foxglove_view.FoxgloveView to replay into as well: its time
                   follows the same clock, and the replay starts once a client watches
    layout         the path of a Foxglove layout file for the view, named to the user
    """
    import rclpy
    from rosgraph_msgs.msg import Clock
    if not rate > 0:
        raise BagError(f'--rate must be > 0, got {rate}')
    if not clock_rate_hz >= 0:
        raise BagError(f'--clock-hz must be >= 0, got {clock_rate_hz}')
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
                if connection.topic == CLOCK_TOPIC and clock_rate_hz > 0:
                    continue  # the player's own /clock replaces it
                try:
                    cls = message_class(connection.msgtype)
                except MessageTypeError as error:
                    raise BagError(f'{connection.topic}: {error}') from None
                publishers[connection.id] = node.create_publisher(
                    cls, connection.topic,
                    publisher_qos(connection.ext.offered_qos_profiles))
            clock = BagClock(node.create_publisher(Clock, CLOCK_TOPIC, CLOCK_QOS)
                             if clock_rate_hz > 0 else None, clock_rate_hz, view)
            sinks = Sinks(publishers, clock, view, connections)
            time.sleep(wait_s)
            if view is not None:
                _wait_for_viewer(view, should_stop, layout)
            return _replay(reader, connections, sinks, rate, should_stop)
        finally:
            node.destroy_node()
    finally:
        reader.close()


class BagClock:
    """/clock and the view's time from the bag's timeline, at most once per 1 / rate_hz."""

    def __init__(self, publisher, rate_hz: float, view=None):
        from rosgraph_msgs.msg import Clock
        self._publisher, self._view = publisher, view
        # Without /clock of its own the view still needs a time.
        self._due = Decimator(rate_hz if rate_hz > 0 or view is None else DEFAULT_CLOCK_RATE_HZ)
        self._msg = Clock()
        self.period_s = self._due.period_ns * 1e-9

    def advance(self, bag_time_ns: int) -> None:
        if not self._due.due(bag_time_ns):
            return
        if self._publisher is not None:
            set_stamp(self._msg.clock, bag_time_ns)
            self._publisher.publish(self._msg)
        if self._view is not None:
            self._view.set_time(bag_time_ns)


class Sinks:
    """Where each recorded message goes: its ROS publisher, its Foxglove channel."""

    def __init__(self, publishers: dict, clock: BagClock, view, connections):
        from quad_tools.foxglove_view import advertise_bag_topics
        self.publishers, self.clock, self.view = publishers, clock, view
        self.view_topics = advertise_bag_topics(view, connections) if view is not None else {}

    def send(self, connection, stamp_ns: int, data) -> None:
        self.clock.advance(stamp_ns)
        publisher = self.publishers.get(connection.id)
        if publisher is not None:
            publisher.publish(data)
        view_topic = self.view_topics.get(connection.id)
        if view_topic is not None:
            view_topic.forward(data, stamp_ns)

    def idle(self, bag_time_ns: int) -> None:
        """Between messages: the clock goes on, latched messages reach new viewers."""
        self.clock.advance(bag_time_ns)
        if self.view is not None:
            self.view.take_events()


def _wait_for_viewer(view, should_stop, layout=None) -> None:
    shown = '' if layout is None else f' (layout: {layout})'
    print(f'quad-bag: Foxglove view on {view.url}{shown}; the replay starts when a client '
          'watches a topic (Ctrl-C to stop)', file=sys.stderr, flush=True)
    while not should_stop() and not any(t.watched for t in view.topics.values()):
        view.take_events()
        time.sleep(VIEWER_POLL_S)
    # The app subscribes to each panel's topics in turn: let them all come first.
    time.sleep(VIEWER_SETTLE_S)
    view.take_events()


def _replay(reader, connections, sinks: Sinks, rate, should_stop) -> int:
    published = 0
    wall_start = time.monotonic()
    bag_start = None
    for connection, stamp, data in reader.messages(connections=connections):
        if should_stop():
            break
        bag_start = stamp if bag_start is None else bag_start
        due = wall_start + (stamp - bag_start) * 1e-9 / rate
        while (delay := due - time.monotonic()) > 0:
            time.sleep(min(delay, sinks.clock.period_s / rate))
            sinks.idle(bag_start + min(round((time.monotonic() - wall_start) * rate * 1e9),
                                       stamp - bag_start))
        sinks.send(connection, stamp, data)
        published += 1
    return published


def main(argv=None, layout=None, view_name: str = 'quad-bag') -> int:
    """quad-bag; `layout` (a Foxglove layout file) and `view_name` (the name the app shows) are
    the bring-up's, for play --foxglove."""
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
    player.add_argument('--clock-hz', type=float, default=DEFAULT_CLOCK_RATE_HZ,
                        help='[Hz of bag time] rate of the /clock published from the bag '
                        f'(default {DEFAULT_CLOCK_RATE_HZ:g}; 0: none, a recorded /clock as is)')
    player.add_argument('--foxglove', type=int, nargs='?', const=DEFAULT_PORT, metavar='PORT',
                        help='replay into a Foxglove view on ws://localhost:PORT as well '
                        f'(default {DEFAULT_PORT}), starting when a client watches')
    try:
        args = parser.parse_args(sys.argv[1:] if argv is None else argv)
        if args.command == 'info':
            print(format_summary(summarize(args.bag)))
            return 0
        return _play_main(args, layout, view_name)
    except (UsageError, BagError, FoxgloveViewError) as error:
        return bad_input('quad-bag', error)


def _play_main(args, layout, view_name: str) -> int:
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    from quad_common.ros_env import configure_ros_environment
    configure_ros_environment()
    # Ctrl-C stops the replay between messages instead of tearing the context down mid-publish:
    # it sets a flag that the loops read. A KeyboardInterrupt would be raised wherever Python
    # next runs, which may be inside a callback of the Foxglove server's extension that does not
    # pass it on (the player then went on waiting for a viewer).
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    interrupted = threading.Event()
    signal.signal(signal.SIGINT, lambda *_: interrupted.set())
    view = None
    try:
        if args.foxglove is not None:
            view = FoxgloveView(args.foxglove, name=view_name)
        count = play(args.bag, args.rate, args.topics, args.wait_s, should_stop=interrupted.is_set,
                     clock_rate_hz=args.clock_hz, view=view, layout=layout)
    finally:
        if view is not None:
            view.close()
        rclpy.try_shutdown()
    stopped = ' (stopped by Ctrl-C)' if interrupted.is_set() else ''
    print(f'quad-bag: published {count} messages{stopped}', file=sys.stderr)
    return 0


if __name__ == '__main__':
    sys.exit(main())
