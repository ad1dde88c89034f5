"""Bridge between the ServoBot ROS 2 topics and the robot's Basic Stamp II."""
