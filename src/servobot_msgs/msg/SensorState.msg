# Binary readings of the ServoBot's 12 sensors, one bit per sensor, in the fixed
# order used everywhere in this project:
#   0-3  tactile   front-left, front-right, rear-right, rear-left corner
#   4-7  infrared  front, right, rear, left edge
#   8-11 ultraviolet front, right, rear, left edge
uint8 NUM_SENSORS=12

std_msgs/Header header    # stamp of the reading; frame_id is the robot base frame
uint16 detected           # bit i set: sensor i detects its stimulus (bitmask, unitless)
uint16 enabled            # bit i set: sensor i is switched on in the design (bitmask, unitless)
uint32 step               # robot step counter at the time of the reading (steps)
