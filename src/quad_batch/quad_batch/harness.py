"""The project's closed-loop harness, imported here only: the core engine reaches it through this
module, so that moving the harness to its own package changes this one line."""
from quad_harness.closed_loop import FlightLog, fly  # noqa: F401 (re-exported)

__all__ = ['FlightLog', 'fly']
