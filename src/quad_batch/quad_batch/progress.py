"""The batch's progress line: missions done, failed and running, and the time left (no Ray)."""
from __future__ import annotations

import dataclasses
import math
import time


def _duration(seconds: float) -> str:
    if not math.isfinite(seconds):
        return '?'
    seconds = int(round(seconds))
    hours, rest = divmod(seconds, 3600)
    minutes, seconds = divmod(rest, 60)
    return f'{hours}h{minutes:02d}m' if hours else f'{minutes}m{seconds:02d}s'


@dataclasses.dataclass
class BatchProgress:
    """Counts of one run of a batch; `skipped` missions were done by an earlier run."""

    total: int
    skipped: int = 0
    done: int = 0
    failed: int = 0
    running: int = 0
    started_at: float = dataclasses.field(default_factory=time.monotonic)

    def finished(self, succeeded: bool) -> None:
        self.done += 1
        self.failed += not succeeded

    @property
    def remaining(self) -> int:
        return self.total - self.skipped - self.done

    def eta_s(self, now: float | None = None) -> float:
        """[s] missions left / missions per second so far in this run (inf before the first)."""
        elapsed = (time.monotonic() if now is None else now) - self.started_at
        if self.done == 0 or elapsed <= 0:
            return math.inf
        return self.remaining * elapsed / self.done

    def bar(self, width: int = 24) -> str:
        finished = self.skipped + self.done
        filled = int(width * finished / self.total) if self.total else width
        return '[' + '#' * filled + '.' * (width - filled) + ']'

    def line(self, now: float | None = None) -> str:
        resumed = f' ({self.skipped} from before)' if self.skipped else ''
        return (f'quad-batch: {self.bar()} {self.skipped + self.done}/{self.total} done'
                f'{resumed}, {self.failed} failed, {self.running} running, '
                f'ETA {_duration(self.eta_s(now))}')
