# tf2_msgs/msg/TFMessage (ROS 2 Jazzy, ros2/geometry2): the transforms of one /tf publication.
# Source of the tf2_msgs package scripts/build_tf2_msgs.py builds, and of the MCAP log's /tf schema without it.
geometry_msgs/TransformStamped[] transforms
