name: double_ridge
title: Double Ridge
description: >-
  Two north-south ridges (x = 110 and x = 200 cm), each of two blocks at the north
  and two at the south, leaving a 90 cm gap around the straight line from start to
  target (the paper evolved a direct approach with a forward UV sensor).
width_cm: 300.0
height_cm: 300.0
# centres of the 30 x 30 cm obstacles (cm); 8 x 900 cm^2 = 8% of the arena
obstacle_size_cm: 30.0
obstacles:
  - [110, 45]
  - [110, 75]
  - [110, 225]
  - [110, 255]
  - [200, 45]
  - [200, 75]
  - [200, 225]
  - [200, 255]
# each generation every obstacle moves by up to +/- this in x and y (cm)
obstacle_jitter_cm: 10.0
ir_lights:
  - [155, 280]
uv_lights:
  - [270, 160]
# true: obstacles are tall and block light (the paper's future work)
occluding_obstacles: false
start: {x_cm: 40.0, y_cm: 150.0, jitter_cm: 10.0}
target: {x_cm: 270.0, y_cm: 160.0}
# a trial succeeds when the robot's centre comes this close to the target (cm)
success_radius_cm: 20.0
