"""`quad-record`: record the running graph into a rosbag2 bag (MCAP, metadata version 9).

    quad-record [-o DIR] [--topics T ...] [--exclude T ...] [--use-sim-time]

Records every topic but the hidden ones (a token starting with '_', such as the copies for
viewers /_view/...), unless --topics names them. Stops on Ctrl-C or SIGTERM and then closes the
bag (a bag exists only once closed).
"""
import datetime
import sys

from rclpy.node import Node

from quad_common.cli import ArgumentParser, UsageError, bad_input
from quad_common.node_main import run_node
from quad_tools.recorder import BagRecorder, RecorderError

RECORDER_NODE = 'quad_recorder'


class RecorderNode(Node):
    """A node that owns one BagRecorder; run_node calls close() on shutdown."""

    def __init__(self, output, topics, exclude):
        super().__init__(RECORDER_NODE)
        self.recorder = BagRecorder(self, output, topics=topics, exclude=exclude)
        self.get_logger().info(f'recording into {output}')

    def close(self):
        self.recorder.close()
        counts = self.recorder.counts()
        print(f'quad-record: closed {self.recorder.path}: {sum(counts.values())} messages on '
              f'{len(counts)} topics', file=sys.stderr)
        for name, lost in sorted(self.recorder.lost().items()):
            print(f'quad-record: {name}: {lost} messages lost before they were recorded',
                  file=sys.stderr)


def parse_arguments(argv):
    parser = ArgumentParser(prog='quad-record', description=__doc__.splitlines()[0])
    stamp = datetime.datetime.now().strftime('%Y_%m_%d-%H_%M_%S')
    parser.add_argument('-o', '--output', default=f'rosbag2_{stamp}',
                        help='bag directory to create (must not exist)')
    parser.add_argument('--topics', nargs='+',
                        help='record only these topics (default: all but the hidden ones)')
    parser.add_argument('--exclude', nargs='+', default=(), help='topics not to record')
    parser.add_argument('--use-sim-time', action='store_true',
                        help='stamp messages with /clock time instead of the wall clock')
    return parser.parse_args(argv)


def main(argv=None) -> int:
    try:
        args = parse_arguments(sys.argv[1:] if argv is None else argv)
    except UsageError as error:
        return bad_input('quad-record', error)
    ros_args = ['quad-record']
    if args.use_sim_time:
        ros_args += ['--ros-args', '-p', 'use_sim_time:=true']
    return run_node(lambda: RecorderNode(args.output, args.topics, args.exclude), ros_args,
                    startup_errors=(RecorderError,))


if __name__ == '__main__':
    sys.exit(main())
