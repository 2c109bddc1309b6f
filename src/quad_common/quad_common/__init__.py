"""Shared pieces of the quadflight nodes: topic names, QoS, typed parameters, stamps, DDS set-up.

The modules here that import rclpy (`parameters`, `node_main`, `qos`) are for node modules only;
the pure cores of the other packages must not import them.
"""
