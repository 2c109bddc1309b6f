"""quad_bringup: orchestrator, recorder, bag and topic tools, flight report."""
