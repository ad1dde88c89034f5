# The robot's measured turn gaits: displacement per step cycle in the robot frame,
# each with the half-width of its uniform noise. Arrays of length NUM_GAITS (16).
float64[] forward_cm           # mean forward displacement per step (cm)
float64[] lateral_cm           # mean displacement to the left per step (cm)
float64[] turn_deg             # mean heading change per step, counter-clockwise (degrees)
float64[] forward_noise_cm     # uniform noise half-width on forward (cm)
float64[] lateral_noise_cm     # uniform noise half-width on lateral (cm)
float64[] turn_noise_deg       # uniform noise half-width on turn (degrees)
