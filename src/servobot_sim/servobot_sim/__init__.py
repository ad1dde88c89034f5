"""ServoBot simulator: the model (pure numpy/numba, no rclpy) and its ROS 2 nodes."""
