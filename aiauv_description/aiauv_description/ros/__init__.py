"""ROS 2 node runtime shared by every AIAUV node: node base, executor, container, QoS,
diagnostics, stamps and the one parameter layer (the message bytes are in
:mod:`aiauv_description.messages`). The cores never import this subpackage."""
