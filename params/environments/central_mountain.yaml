name: central_mountain
title: Central Mountain
description: >-
  A solid 60 x 120 cm mountain of eight blocks in the middle of the arena, between
  start and target: the robot must go round it to the north or south (the paper
  evolved wall following here).
width_cm: 300.0
height_cm: 300.0
# centres of the 30 x 30 cm obstacles (cm); 8 x 900 cm^2 = 8% of the arena
obstacle_size_cm: 30.0
obstacles:
  - [135, 105]
  - [165, 105]
  - [135, 135]
  - [165, 135]
  - [135, 165]
  - [165, 165]
  - [135, 195]
  - [165, 195]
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
