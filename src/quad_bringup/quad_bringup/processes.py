"""Child processes of the orchestrator: start each node's console script, stop them in order.

Stopping escalates as a ROS user expects from a launch system: SIGINT, then SIGTERM, then SIGKILL,
each after a timeout. Children also get SIGTERM from the kernel if the orchestrator dies
(PR_SET_PDEATHSIG), so an orchestrator killed with SIGKILL leaves no orphans. Each child runs in
its own session: a Ctrl-C at the terminal reaches only the orchestrator, which then stops the
children in order (nodes first, the recorder last, so the bag sees the end of the flight).
"""
import ctypes
import dataclasses
import os
import pathlib
import signal
import subprocess
import sys
import time

PR_SET_PDEATHSIG = 1


def _die_with_parent() -> None:  # pragma: no cover - runs in the child between fork and exec
    ctypes.CDLL('libc.so.6', use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGTERM)


def _child_setup(niceness: int):
    """What runs in the child between fork and exec: die with the parent, then lower the
    priority by `niceness` (0: unchanged)."""
    def setup() -> None:  # pragma: no cover - runs in the child
        _die_with_parent()
        if niceness:
            os.nice(niceness)
    return setup


@dataclasses.dataclass(frozen=True)
class StopTimeouts:
    """[s] how long each signal is given before the next, harsher one."""

    sigint_s: float = 10.0
    sigterm_s: float = 5.0
    sigkill_s: float = 5.0


def console_script(package: str, script: str) -> pathlib.Path:
    """Where `script` of `package` is installed: <prefix>/lib/<package>/ for colcon (ros2 run's
    layout, found through the ament index), else this interpreter's bin/ (pip, the venv)."""
    from ament_index_python.packages import PackageNotFoundError, get_package_prefix
    try:
        candidate = pathlib.Path(get_package_prefix(package)) / 'lib' / package / script
        if candidate.exists():
            return candidate
    except PackageNotFoundError:
        pass
    candidate = pathlib.Path(sys.prefix) / 'bin' / script
    if not candidate.exists():
        raise FileNotFoundError(f'{script} of {package} is installed neither under the ament '
                                f'index (lib/{package}/) nor in {sys.prefix}/bin')
    return candidate


class NodeProcess:
    """One console script of a package, started with `arguments`, output into `log_path`, at
    `niceness` below this process's priority."""

    def __init__(self, name: str, package: str, script: str, arguments, log_path: pathlib.Path,
                 env=None, niceness: int = 0):
        self.name = name
        self.command = [str(console_script(package, script)), *map(str, arguments)]
        self.log_path = log_path
        log_path.parent.mkdir(parents=True, exist_ok=True)
        self._log = open(log_path, 'wb')
        self.process = subprocess.Popen(
            self.command, stdout=self._log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
            env=env, start_new_session=True, preexec_fn=_child_setup(niceness))

    @property
    def pid(self) -> int:
        return self.process.pid

    def exit_code(self):
        """The exit code, or None while it runs."""
        return self.process.poll()

    def log_tail(self, lines: int = 5) -> str:
        self._log.flush()
        text = self.log_path.read_text(errors='replace').strip().splitlines()
        return '\n'.join(text[-lines:])

    def close_log(self) -> None:
        self._log.close()


def stop_all(processes, timeouts: StopTimeouts = StopTimeouts()) -> dict:
    """Stop every process: SIGINT to all at once, then escalate for those still running.

    Returns name -> how it ended. Signalling together keeps a shutdown of N nodes at one
    timeout, not N.
    """
    running = [p for p in processes if p.exit_code() is None]
    results = {p.name: 'exited' for p in processes if p not in running}
    for sig, timeout in ((signal.SIGINT, timeouts.sigint_s),
                         (signal.SIGTERM, timeouts.sigterm_s),
                         (signal.SIGKILL, timeouts.sigkill_s)):
        for process in running:
            try:
                os.kill(process.pid, sig)
                results[process.name] = sig.name
            except ProcessLookupError:
                pass
        deadline = time.monotonic() + timeout
        for process in running:
            try:
                process.process.wait(timeout=max(deadline - time.monotonic(), 0.0))
            except subprocess.TimeoutExpired:
                pass
        running = [p for p in running if p.exit_code() is None]
        if not running:
            break
    for process in processes:
        process.close_log()
    return results
