"""Helpers for node tests on a private rclpy Context."""
import time


def spin_until(executor, predicate, timeout_s: float = 10.0, step_s: float = 0.01) -> bool:
    """Spin `executor` until `predicate()` is true or `timeout_s` of wall time passed."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if predicate():
            return True
        executor.spin_once(timeout_sec=step_s)
    return predicate()
