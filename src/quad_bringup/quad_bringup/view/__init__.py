"""The live view: quad-foxglove (foxglove_bridge) serves the running graph to the Foxglove app
through quad_tools.foxglove_view, with the shipped layout (foxglove_layout). Nothing here imports
the mission (tests/foundation/test_layers.py)."""
