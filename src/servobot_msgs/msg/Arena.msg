# A walled arena with axis-aligned rectangular obstacles and point lights.
# Coordinates: origin at the south-west corner, x east, y north (cm).
string name                    # environment name, e.g. "central_mountain"
float64 width_cm               # extent in x (cm)
float64 height_cm              # extent in y (cm)
float64[] obstacle_min_x_cm    # per obstacle: west edge (cm)
float64[] obstacle_min_y_cm    # per obstacle: south edge (cm)
float64[] obstacle_max_x_cm    # per obstacle: east edge (cm)
float64[] obstacle_max_y_cm    # per obstacle: north edge (cm)
float64[] ir_light_x_cm        # per infrared light: x (cm)
float64[] ir_light_y_cm        # per infrared light: y (cm)
float64[] uv_light_x_cm        # per ultraviolet light: x (cm)
float64[] uv_light_y_cm        # per ultraviolet light: y (cm)
bool occluding_obstacles       # true: obstacles are tall and block light
float64 start_x_cm             # centre of the start region, x (cm)
float64 start_y_cm             # centre of the start region, y (cm)
float64 start_jitter_cm        # start position uniform within +/- this in x and y (cm)
float64 target_x_cm            # target position, x (cm)
float64 target_y_cm            # target position, y (cm)
float64 success_radius_cm      # a trial succeeds when the robot centre is this close to the target (cm)
