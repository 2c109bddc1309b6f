"""quad_planner: world files, 3-D occupancy map, A*/Dijkstra, waypoint pruning; planner node."""
