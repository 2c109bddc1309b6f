"""Each whole-graph test on a ROS domain of its own, and no graph outliving its test."""
import itertools

import pytest

from tests.conftest import TEST_DOMAIN_ID
from tests.graph.flights import end_survivors

# Domains 1..200, from the run's own (tests/conftest.py) on: a graph that a failed test left
# behind cannot answer the next test's goals.
_domains = (1 + (TEST_DOMAIN_ID + offset) % 200 for offset in itertools.count(1))


@pytest.fixture(autouse=True)
def graph_of_its_own(monkeypatch):
    monkeypatch.setenv('ROS_DOMAIN_ID', str(next(_domains)))
    yield
    end_survivors()
