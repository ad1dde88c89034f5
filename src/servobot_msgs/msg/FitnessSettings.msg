# The paper's fitness function (its Fig. 3) and the choices the paper leaves open.
uint8 COMBINE_MEAN=0           # design fitness = mean over trials
uint8 COMBINE_MIN=1            # design fitness = worst trial
uint8 COMBINE_MAX=2            # design fitness = best trial
uint8 PRIORITY_LOWEST_INDEX=0  # several rules fire: the lowest sensor index wins (tactile first)
uint8 PRIORITY_HIGHEST_INDEX=1 # several rules fire: the highest sensor index wins (UV first)

float64 sensor_off_weight      # fitness per sensor switched off on success (fitness/sensor), paper 50
float64 time_weight            # fitness per unused step on success (fitness/step), paper 50
float64 goal_bonus             # added on success (fitness), paper unstated, default 0
float64 distance_weight        # fitness per cm closer than failure_reference_cm on failure (fitness/cm), paper 20
float64 failure_reference_cm   # distance that scores 0 on failure (cm), paper 424
uint8 trial_combine            # one of the COMBINE_* constants (enum)
uint8 rule_priority            # one of the PRIORITY_* constants (enum)
