"""quad_tools: generic ROS 2 tools, stand-ins for ros2cli and rosbag2 (which PyPI lacks).

topic (quad-topic list/echo/hz/pub), record and recorder (quad-record, MCAP bags), bag
(quad-bag info/play), messages (the message-type registry), bagtypes (message definitions and
type hashes), graph (graph introspection, QoS matching) and foxglove_view (a Foxglove WebSocket
server of raw CDR messages). They work on any ROS 2 graph: nothing here knows quadrotors, and
no module imports a node package or quad_bringup (tests/foundation/test_layers.py).
"""
