"""ROS domain ids for concurrent missions: each mission's graph on a domain of its own, so that
concurrent missions never see each other's topics (no Ray, no rclpy).

Fast DDS maps a domain id to UDP ports; the ids it accepts with the default port parameters are
0..101 and 215..232 (ROS 2's "The ROS_DOMAIN_ID" page). With ROS_AUTOMATIC_DISCOVERY_RANGE
LOCALHOST, missions on different machines of a cluster never meet, so one pool per batch is
enough: the driver hands an id to a mission when it starts and takes it back when it ends.
"""
from __future__ import annotations

import os

VALID_DOMAIN_IDS = tuple(range(0, 102)) + tuple(range(215, 233))


class DomainPool:
    """The free domain ids of one batch. `offset` rotates the pool (default: by the process id),
    so that two batches, or a batch and a test run, started side by side on one machine start
    from different ids."""

    def __init__(self, offset: int | None = None, ids=VALID_DOMAIN_IDS):
        offset = os.getpid() if offset is None else offset
        start = offset % len(ids)
        self._free = list(ids[start:] + ids[:start])
        self._taken = set()

    def __len__(self) -> int:
        return len(self._free)

    def take(self) -> int:
        """A free domain id (IndexError when every id is in use)."""
        if not self._free:
            raise IndexError('every ROS domain id is in use')
        domain = self._free.pop(0)
        self._taken.add(domain)
        return domain

    def give_back(self, domain: int) -> None:
        if domain in self._taken:
            self._taken.remove(domain)
            self._free.append(domain)
