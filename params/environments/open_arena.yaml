name: open_arena
title: Open Arena
description: >-
  The walled 300 x 300 cm colony with no obstacles: the start region, lights and
  target of the paper's environments, for tests and first trials on the robot.
width_cm: 300.0
height_cm: 300.0
obstacle_size_cm: 30.0
obstacles: []
obstacle_jitter_cm: 10.0
ir_lights:
  - [150, 280]
uv_lights:
  - [270, 160]
occluding_obstacles: false
start: {x_cm: 40.0, y_cm: 150.0, jitter_cm: 10.0}
target: {x_cm: 270.0, y_cm: 160.0}
success_radius_cm: 20.0
