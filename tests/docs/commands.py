"""The commands of README.md and docs/*.md, as a reader runs them.

A ```sh block holds commands to run; a ```text block a synopsis (usage, not run: its options are
checked against the command's --help). A command is a line of a sh block with its backslash
continuations; comment lines are prose. A page's blocks run in order, each command through bash
exactly as written, in a fresh directory that has the checkout's files (symlinked: config/,
the Makefile, .venv ...), so relative paths work and what the commands write stays apart. Each
command is a bash of its own, with .venv/bin first on PATH (as after `source
.venv/bin/activate`, which the README's tour runs, to no further effect here).

Commands that run until Ctrl-C (quad-fly --wait-for-goal, quad-record, quad-foxglove, the node
executables, quad-topic pub/echo/hz without an end) run in the background as in a terminal of
their own: the next command runs once the server says it is ready (a node executable: once its
node is on the graph), and at the end of its block
each gets SIGINT (Ctrl-C) and must end with 0 or 130. Any other command must exit 0, or with the
code its trailing comment names ('# exits 2: ...').
"""
import dataclasses
import os
import pathlib
import re
import shlex
import signal
import subprocess
import sys
import time

REPOSITORY = pathlib.Path(__file__).resolve().parents[2]
PAGES = [REPOSITORY / 'README.md', *sorted((REPOSITORY / 'docs').glob('*.md'))]
# Not run: the test suite itself.
NOT_RUN = {
    'make test': 'it is this test suite',
    'make bench': 'it builds .venv-rotorpy from PyPI and runs every benchmark (many minutes); '
                  'the benchmarks are not tests',
}
# [s] a command that does not end (or a server that does not say it is ready) in this long fails
COMMAND_TIMEOUT_S = 300
# [s] how long a server gets to end after SIGINT
STOP_TIMEOUT_S = 60
# The node of each node executable, which is ready once the graph lists it.
NODE_OF = {'quad-planner-node': 'quad_planner', 'quad-trajectory-node': 'quad_trajectory',
           'quad-controller-node': 'quad_control', 'quad-sim-node': 'quad_sim',
           'quad-onboard-node': 'quad_sim'}
FENCE = re.compile(r'^(\s*)```(\w*)\s*$')
EXITS = re.compile(r'#.*\bexits? (\d+)\b')


@dataclasses.dataclass
class Block:
    page: pathlib.Path
    line: int        # of the opening fence, 1-based
    language: str    # 'sh' or 'text'
    text: str

    @property
    def where(self) -> str:
        return f'{self.page.relative_to(REPOSITORY)}:{self.line}'

    def commands(self) -> list:
        """Each command with its continuation lines joined as bash joins them."""
        commands, pending = [], ''
        for line in self.text.splitlines():
            if not pending and (not line.strip() or line.lstrip().startswith('#')):
                continue
            pending += line + '\n'
            if not line.endswith('\\'):
                commands.append(pending.rstrip('\n'))
                pending = ''
        if pending:
            commands.append(pending.rstrip('\n'))
        return commands


def blocks(page: pathlib.Path) -> list:
    """The fenced blocks of a page; a block indented in a list item loses its indentation."""
    found, language, start, indent, lines = [], None, 0, 0, []
    for number, line in enumerate(page.read_text().splitlines(), start=1):
        match = FENCE.match(line)
        if match and language is None:
            language, start, lines = match.group(2) or 'plain', number, []
            indent = len(match.group(1))
        elif line.strip() == '```' and language is not None:
            found.append(Block(page, start, language, '\n'.join(lines)))
            language = None
        elif language is not None:
            lines.append(line[indent:] if line[:indent].isspace() else line)
    return found


def words(command: str) -> list:
    """The command's words, without a trailing comment (for classifying it; bash runs it)."""
    return shlex.split(command.replace('\\\n', ' '), comments=True)


class NodeOnTheGraph(str):
    """A server that is ready once the graph lists this node."""


def readiness(command: str):
    """None for a command that ends by itself; else the text its output shows once it is ready,
    or the NodeOnTheGraph it starts."""
    argv = words(command)
    if not argv:
        return None
    program, rest = argv[0], argv[1:]
    if program == 'quad-fly':
        return 'flying the goals published on' if '--wait-for-goal' in rest else None
    if program == 'quad-record':
        return 'recording into'
    if program == 'quad-foxglove' or (program == 'quad-bag' and '--foxglove' in rest):
        return 'Foxglove view on'
    if program in NODE_OF:
        return NodeOnTheGraph(NODE_OF[program])
    if program == 'quad-topic' and rest:
        ends = {'pub': ('--once', '--times'), 'echo': ('--once',), 'hz': ('--duration',)}
        if rest[0] in ends and not any(flag in rest for flag in ends[rest[0]]):
            return {'pub': 'publishing #', 'echo': '---', 'hz': 'average rate'}[rest[0]]
    return None


def expected_exit_code(command: str) -> int:
    last = command.splitlines()[-1]
    match = EXITS.search(last) if '#' in last else None
    return int(match.group(1)) if match else 0


def runs_something(page: pathlib.Path) -> bool:
    return any(' '.join(words(c)) not in NOT_RUN for b in blocks(page) if b.language == 'sh'
               for c in b.commands() if words(c))


def needs_a_flight(page: pathlib.Path) -> bool:
    """Whether the page's commands fly (the graph tier): quad-fly, or make demo."""
    run = [words(c) for b in blocks(page) if b.language == 'sh' for c in b.commands()
           if ' '.join(words(c)) not in NOT_RUN]
    return any(argv[:1] == ['quad-fly'] or argv[:1] == ['make'] for argv in run)


def workspace(directory: pathlib.Path) -> pathlib.Path:
    """`directory`, empty, given the checkout's top-level entries as symlinks (but out/, build/
    and .git)."""
    for entry in REPOSITORY.iterdir():
        if entry.name not in ('out', 'build', '.git'):
            (directory / entry.name).symlink_to(entry)
    return directory


def environment() -> dict:
    bin_dir = str(pathlib.Path(sys.prefix) / 'bin')
    return dict(os.environ, PATH=f'{bin_dir}{os.pathsep}{os.environ.get("PATH", "")}',
                PYTHONUNBUFFERED='1')


class Session:
    """The terminals of one page: commands run in `cwd`, servers in the background."""

    def __init__(self, cwd: pathlib.Path):
        self.cwd, self.env = cwd, environment()
        self.servers = []   # (command, process, log path)
        self.transcript = []
        self._context = self._node = None  # to look at the graph, made when first needed

    def close(self) -> None:
        if self._context is not None:
            import rclpy
            self._node.destroy_node()
            rclpy.try_shutdown(context=self._context)

    def _on_the_graph(self, name: str) -> bool:
        import rclpy
        if self._context is None:
            self._context = rclpy.Context()
            rclpy.init(context=self._context)  # on ROS_DOMAIN_ID, as the commands
            self._node = rclpy.create_node('docs_commands_probe', context=self._context)
        return name in self._node.get_node_names()

    def run_block(self, block: Block) -> None:
        try:
            for command in block.commands():
                if ' '.join(words(command)) in NOT_RUN:
                    continue
                ready = readiness(command)
                if ready is None:
                    self._run(command, block)
                else:
                    self._start(command, ready, block)
        finally:
            self.stop_servers(block)

    def _run(self, command: str, block: Block) -> None:
        process = subprocess.Popen(['bash', '-c', command], cwd=self.cwd, env=self.env,
                                   stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                   start_new_session=True)
        try:
            output, errors = process.communicate(timeout=COMMAND_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            os.killpg(process.pid, signal.SIGKILL)  # and whatever it started
            output, errors = process.communicate()
            raise AssertionError(f'{block.where}: `{command}` ran {COMMAND_TIMEOUT_S} s:\n'
                                 f'{output[-3000:]}{errors[-3000:]}') from None
        self.transcript.append(f'$ {command}\n{output}{errors}')
        wanted = expected_exit_code(command)
        assert process.returncode == wanted, (
            f'{block.where}: `{command}` exited {process.returncode}, not {wanted}:\n'
            f'{output[-3000:]}{errors[-3000:]}')
        assert 'Traceback' not in errors, f'{block.where}: `{command}`:\n{errors}'

    def _start(self, command: str, ready: str, block: Block) -> None:
        log = self.cwd / f'.server-{len(self.servers)}.log'
        with open(log, 'w') as output:
            process = subprocess.Popen(['bash', '-c', f'exec {command}'], cwd=self.cwd,
                                       env=self.env, stdout=output, stderr=subprocess.STDOUT,
                                       start_new_session=True)
        self.servers.append((command, process, log))
        deadline = time.monotonic() + COMMAND_TIMEOUT_S
        while time.monotonic() < deadline:
            assert process.poll() is None, (
                f'{block.where}: `{command}` ended ({process.returncode}) before it was '
                f'ready:\n{log.read_text()[-3000:]}')
            if (self._on_the_graph(ready) if isinstance(ready, NodeOnTheGraph)
                    else ready in log.read_text()):
                return
            time.sleep(0.1)
        raise AssertionError(f'{block.where}: `{command}` was not ready ({ready!r}) within '
                             f'{COMMAND_TIMEOUT_S} s:\n{log.read_text()[-3000:]}')

    def stop_servers(self, block: Block) -> None:
        """Ctrl-C to each server, the last started first; they must end with 0 or 130."""
        failures = []
        while self.servers:
            command, process, log = self.servers.pop()
            if process.poll() is None:
                os.killpg(process.pid, signal.SIGINT)
                try:
                    process.wait(timeout=STOP_TIMEOUT_S)
                except subprocess.TimeoutExpired:
                    os.killpg(process.pid, signal.SIGKILL)
                    process.wait()
            text = log.read_text()
            self.transcript.append(f'$ {command}  (until Ctrl-C)\n{text}')
            if process.returncode not in (0, 130) or 'Traceback' in text:
                failures.append(f'`{command}` ended with {process.returncode}:\n{text[-3000:]}')
        assert not failures, f'{block.where}: ' + '\n'.join(failures)
