# A complete ServoBot design: sensor morphology plus the 13-rule reactive controller.
SensorSpec[12] sensors    # in the fixed sensor order (see SensorState.msg)
uint8 default_gait        # gait of rule 12, taken when no enabled sensor detects (gait index 0-15)
