# One sensor of a robot design, as the GA decodes it from a genome.
uint8 KIND_TACTILE=0
uint8 KIND_INFRARED=1
uint8 KIND_ULTRAVIOLET=2

uint8 kind                # one of the KIND_* constants (enum)
bool enabled              # true: the sensor is fitted and switched on
float64 heading_deg       # heading from the robot's forward axis, counter-clockwise (degrees)
float64 range_cm          # light detection cutoff (cm); 0 for tactile sensors, whose reach is fixed
uint8 rule_gait           # gait taken when this sensor's rule fires (gait index 0-15)
