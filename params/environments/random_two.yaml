name: random_two
title: Random Two
description: >-
  Eight blocks in two staggered north-south columns (x = 130 and x = 190 cm): each
  gap of the first column is closed by a block of the second, and the corridor
  between the columns is just the robot's width. With the +/-10 cm jitter the way
  through opens and closes at random, so it is rarely passable (the paper's failed
  environment).
width_cm: 300.0
height_cm: 300.0
# centres of the 30 x 30 cm obstacles (cm); 8 x 900 cm^2 = 8% of the arena
obstacle_size_cm: 30.0
obstacles:
  - [130, 30]
  - [130, 100]
  - [130, 170]
  - [130, 240]
  - [190, 65]
  - [190, 135]
  - [190, 205]
  - [190, 275]
# each generation every obstacle moves by up to +/- this in x and y (cm)
obstacle_jitter_cm: 10.0
ir_lights:
  - [160, 290]
uv_lights:
  - [270, 160]
# true: obstacles are tall and block light (the paper's future work)
occluding_obstacles: false
start: {x_cm: 40.0, y_cm: 150.0, jitter_cm: 10.0}
target: {x_cm: 270.0, y_cm: 160.0}
# a trial succeeds when the robot's centre comes this close to the target (cm)
success_radius_cm: 20.0
