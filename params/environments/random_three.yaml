name: random_three
title: Random Three
description: >-
  Eight blocks scattered off the straight line from start to target, several of
  them close on the left (north) flank of that line: a clear path for a direct
  approach (the paper evolved a forward UV sensor and a left tactile sensor).
width_cm: 300.0
height_cm: 300.0
# centres of the 30 x 30 cm obstacles (cm); 8 x 900 cm^2 = 8% of the arena
obstacle_size_cm: 30.0
obstacles:
  - [90, 250]
  - [110, 95]
  - [140, 200]
  - [175, 80]
  - [200, 230]
  - [225, 105]
  - [250, 240]
  - [130, 30]
# each generation every obstacle moves by up to +/- this in x and y (cm)
obstacle_jitter_cm: 10.0
ir_lights:
  - [150, 280]
uv_lights:
  - [270, 160]
# true: obstacles are tall and block light (the paper's future work)
occluding_obstacles: false
start: {x_cm: 40.0, y_cm: 150.0, jitter_cm: 10.0}
target: {x_cm: 270.0, y_cm: 160.0}
# a trial succeeds when the robot's centre comes this close to the target (cm)
success_radius_cm: 20.0
