description: >-
  The 30 x 30 cm sensor base of the ServoBot and its 12 sensor mounts, in the
  project's fixed order: tactile front-left, front-right, rear-right, rear-left
  (corners); infrared front, right, rear, left; ultraviolet front, right, rear,
  left (edge centres). Mount points are in the robot frame, x forward and y to
  the left of the centre (cm). The paper's Fig. 2 (spreads, tactile length) is
  not available: the spreads and the tactile reach below are this project's
  choices, to be replaced by a user's measurements.
base_size_cm: 30.0
mount_x_cm: [15.0, 15.0, -15.0, -15.0, 15.0, 0.0, -15.0, 0.0, 15.0, 0.0, -15.0, 0.0]
mount_y_cm: [15.0, -15.0, -15.0, 15.0, 0.0, -15.0, 0.0, 15.0, 0.0, -15.0, 0.0, 15.0]
# full opening angle of each sensor's cone (degrees)
spread_deg: [30.0, 30.0, 30.0, 30.0, 30.0, 30.0, 30.0, 30.0, 30.0, 30.0, 30.0, 30.0]
# length of a tactile feeler from its corner (cm)
tactile_reach_cm: 10.0
# the paper: 32 equal choices of light range, the longest 434 cm
max_light_range_cm: 434.0
light_range_choices: 32
