"""quad_harness: the pure cores chained without ROS (no rclpy, no messages).

closed_loop flies the quad_sim simulator under the quad_control controller in the same lock-step
as the graph: the closed-loop tests and benchmarks use it, and a batch engine runs many flights
through it.
"""
