"""Each page's commands on a ROS domain of their own (as the whole-graph tests)."""
from tests.graph.conftest import graph_of_its_own  # noqa: F401
