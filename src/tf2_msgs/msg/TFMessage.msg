# The message of /tf and /tf_static: a batch of transforms, each from header.frame_id (the parent)
# to child_frame_id at header.stamp. The same definition as ROS 2 Jazzy's tf2_msgs/msg/TFMessage,
# so that its RIHS01 type hash, and hence every tf tool, RViz and Foxglove, accept it.
geometry_msgs/TransformStamped[] transforms
