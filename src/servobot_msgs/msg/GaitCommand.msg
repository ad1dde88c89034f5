# One gait for the ServoBot to walk for one step cycle.
uint8 NUM_GAITS=16

std_msgs/Header header    # stamp of the command
uint8 gait                # gait index 0-15 into the gait table, 0 = sharpest left turn (index)
uint32 step               # step counter of the SensorState this answers (steps)
