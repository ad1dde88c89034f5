# Fixed geometry of the 30 x 30 cm sensor base, 12 entries per array in sensor order.
float64 base_size_cm           # side of the square sensor base and robot footprint (cm)
float64[] mount_x_cm           # mount point forward of the robot centre (cm)
float64[] mount_y_cm           # mount point left of the robot centre (cm)
float64[] spread_deg           # full opening angle of the sensor's cone (degrees)
float64 tactile_reach_cm       # length of a tactile feeler (cm)
