name: random_one
title: Random One
description: >-
  Eight blocks scattered over the middle of the arena with wide gaps; the straight
  line to the target is partly blocked.
width_cm: 300.0
height_cm: 300.0
# centres of the 30 x 30 cm obstacles (cm); 8 x 900 cm^2 = 8% of the arena
obstacle_size_cm: 30.0
obstacles:
  - [95, 215]
  - [110, 75]
  - [160, 125]
  - [165, 250]
  - [205, 195]
  - [215, 60]
  - [240, 250]
  - [250, 100]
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
