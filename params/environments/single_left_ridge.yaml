name: single_left_ridge
title: Single Left Ridge
description: >-
  One ridge of eight blocks at x = 150 cm hanging from the north wall (on the left
  of a robot facing the target) down to y = 60 cm, leaving a 60 cm gap by the
  south wall (the paper evolved wall following).
width_cm: 300.0
height_cm: 300.0
# centres of the 30 x 30 cm obstacles (cm); 8 x 900 cm^2 = 8% of the arena
obstacle_size_cm: 30.0
obstacles:
  - [150, 285]
  - [150, 255]
  - [150, 225]
  - [150, 195]
  - [150, 165]
  - [150, 135]
  - [150, 105]
  - [150, 75]
# each generation every obstacle moves by up to +/- this in x and y (cm)
obstacle_jitter_cm: 10.0
ir_lights:
  - [150, 25]
uv_lights:
  - [270, 160]
# true: obstacles are tall and block light (the paper's future work)
occluding_obstacles: false
start: {x_cm: 40.0, y_cm: 150.0, jitter_cm: 10.0}
target: {x_cm: 270.0, y_cm: 160.0}
# a trial succeeds when the robot's centre comes this close to the target (cm)
success_radius_cm: 20.0
