"""ROS 2 node plumbing shared by every AIAUV node: node base, executor, wire format (CDR <-> numpy),
QoS, diagnostics and the one parameter layer. The cores never import this subpackage."""
