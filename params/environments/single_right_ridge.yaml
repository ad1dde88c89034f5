name: single_right_ridge
title: Single Right Ridge
description: >-
  One ridge of eight blocks at x = 150 cm standing on the south wall (on the right
  of a robot facing the target) up to y = 240 cm, leaving a narrow 60 cm gap by
  the north wall that the robot must find and turn out of.
width_cm: 300.0
height_cm: 300.0
# centres of the 30 x 30 cm obstacles (cm); 8 x 900 cm^2 = 8% of the arena
obstacle_size_cm: 30.0
obstacles:
  - [150, 15]
  - [150, 45]
  - [150, 75]
  - [150, 105]
  - [150, 135]
  - [150, 165]
  - [150, 195]
  - [150, 225]
# each generation every obstacle moves by up to +/- this in x and y (cm)
obstacle_jitter_cm: 10.0
ir_lights:
  - [150, 275]
uv_lights:
  - [270, 160]
# true: obstacles are tall and block light (the paper's future work)
occluding_obstacles: false
start: {x_cm: 40.0, y_cm: 150.0, jitter_cm: 10.0}
target: {x_cm: 270.0, y_cm: 160.0}
# a trial succeeds when the robot's centre comes this close to the target (cm)
success_radius_cm: 20.0
