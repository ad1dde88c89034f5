"""Publish a known SensorState sequence (steps 0..count-1) for the cross-process test."""

import sys

import rclpy
from rclpy.qos import qos_profile_sensor_data
from servobot_msgs.msg import SensorState


def main():
    count = int(sys.argv[1])
    rclpy.init()
    node = rclpy.create_node('sensor_state_test_publisher')
    publisher = node.create_publisher(SensorState, 'sensor_state', qos_profile_sensor_data)
    # Publish until a subscriber has matched, then the sequence, then keep repeating it
    # (sensor-data QoS is best effort: the test asks that one copy of each arrives).
    step = 0
    while rclpy.ok():
        if publisher.get_subscription_count() > 0:
            message = SensorState()
            message.header.stamp = node.get_clock().now().to_msg()
            message.header.frame_id = 'base_link'
            message.detected = (0b101000000001 + step) & 0xFFF
            message.enabled = 0b111100001111
            message.step = step
            publisher.publish(message)
            step = (step + 1) % count
        rclpy.spin_once(node, timeout_sec=0.01)


if __name__ == '__main__':
    try:
        main()
    except KeyboardInterrupt:
        pass
