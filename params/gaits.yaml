description: >-
  The ServoBot's 16 turn gaits, from the sharpest left turn (0) to the sharpest
  right (15). Per gait: the mean forward and leftward displacement (cm) and
  heading change (degrees, counter-clockwise) of one step cycle, and the half-width
  of the uniform noise on each. The paper's measured values are not published;
  these are reconstructed so that the straightest gaits walk about 9 cm a step
  (a successful agent then crosses the ~230 cm in 30-60 steps and scores 80-90%
  of 15600, as the paper reports) and sharper turns walk shorter, down to a
  near-pivot. Replace this file with your own robot's measurements.
gaits:
  - {name: left_40, forward_cm: 3.0, lateral_cm: 0.5, turn_deg: 40, forward_noise_cm: 1.0, lateral_noise_cm: 0.5, turn_noise_deg: 3.0}
  - {name: left_32, forward_cm: 4.4, lateral_cm: 0.4, turn_deg: 32, forward_noise_cm: 1.0, lateral_noise_cm: 0.5, turn_noise_deg: 3.0}
  - {name: left_25, forward_cm: 5.6, lateral_cm: 0.31, turn_deg: 25, forward_noise_cm: 1.0, lateral_noise_cm: 0.5, turn_noise_deg: 3.0}
  - {name: left_19, forward_cm: 6.5, lateral_cm: 0.24, turn_deg: 19, forward_noise_cm: 1.0, lateral_noise_cm: 0.5, turn_noise_deg: 3.0}
  - {name: left_14, forward_cm: 7.3, lateral_cm: 0.18, turn_deg: 14, forward_noise_cm: 1.0, lateral_noise_cm: 0.5, turn_noise_deg: 3.0}
  - {name: left_9, forward_cm: 8.0, lateral_cm: 0.11, turn_deg: 9, forward_noise_cm: 1.0, lateral_noise_cm: 0.5, turn_noise_deg: 3.0}
  - {name: left_5, forward_cm: 8.5, lateral_cm: 0.06, turn_deg: 5, forward_noise_cm: 1.0, lateral_noise_cm: 0.5, turn_noise_deg: 3.0}
  - {name: left_2, forward_cm: 8.8, lateral_cm: 0.03, turn_deg: 2, forward_noise_cm: 1.0, lateral_noise_cm: 0.5, turn_noise_deg: 3.0}
  - {name: right_2, forward_cm: 8.8, lateral_cm: -0.03, turn_deg: -2, forward_noise_cm: 1.0, lateral_noise_cm: 0.5, turn_noise_deg: 3.0}
  - {name: right_5, forward_cm: 8.5, lateral_cm: -0.06, turn_deg: -5, forward_noise_cm: 1.0, lateral_noise_cm: 0.5, turn_noise_deg: 3.0}
  - {name: right_9, forward_cm: 8.0, lateral_cm: -0.11, turn_deg: -9, forward_noise_cm: 1.0, lateral_noise_cm: 0.5, turn_noise_deg: 3.0}
  - {name: right_14, forward_cm: 7.3, lateral_cm: -0.18, turn_deg: -14, forward_noise_cm: 1.0, lateral_noise_cm: 0.5, turn_noise_deg: 3.0}
  - {name: right_19, forward_cm: 6.5, lateral_cm: -0.24, turn_deg: -19, forward_noise_cm: 1.0, lateral_noise_cm: 0.5, turn_noise_deg: 3.0}
  - {name: right_25, forward_cm: 5.6, lateral_cm: -0.31, turn_deg: -25, forward_noise_cm: 1.0, lateral_noise_cm: 0.5, turn_noise_deg: 3.0}
  - {name: right_32, forward_cm: 4.4, lateral_cm: -0.4, turn_deg: -32, forward_noise_cm: 1.0, lateral_noise_cm: 0.5, turn_noise_deg: 3.0}
  - {name: right_40, forward_cm: 3.0, lateral_cm: -0.5, turn_deg: -40, forward_noise_cm: 1.0, lateral_noise_cm: 0.5, turn_noise_deg: 3.0}
