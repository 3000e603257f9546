# tf2_msgs/msg/TFMessage (ROS 2 Jazzy): the transforms of one /tf publication.
# Kept in this project because tf2_msgs is not installed here: the MCAP log's schema for /tf is built from it.
geometry_msgs/TransformStamped[] transforms
