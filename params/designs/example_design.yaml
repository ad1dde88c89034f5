design:
  sensors:
  - name: tactile_front_left
    kind: tactile
    enabled: true
    heading_deg: 45.0
    range_cm: 0.0
    rule_gait: 13
  - name: tactile_front_right
    kind: tactile
    enabled: true
    heading_deg: -45.0
    range_cm: 0.0
    rule_gait: 2
  - name: tactile_rear_right
    kind: tactile
    enabled: false
    heading_deg: -135.0
    range_cm: 0.0
    rule_gait: 7
  - name: tactile_rear_left
    kind: tactile
    enabled: false
    heading_deg: 135.0
    range_cm: 0.0
    rule_gait: 7
  - name: ir_front
    kind: infrared
    enabled: false
    heading_deg: 0.0
    range_cm: 434.0
    rule_gait: 7
  - name: ir_right
    kind: infrared
    enabled: false
    heading_deg: -90.0
    range_cm: 434.0
    rule_gait: 7
  - name: ir_rear
    kind: infrared
    enabled: false
    heading_deg: 180.0
    range_cm: 434.0
    rule_gait: 7
  - name: ir_left
    kind: infrared
    enabled: false
    heading_deg: 90.0
    range_cm: 434.0
    rule_gait: 7
  - name: uv_front
    kind: ultraviolet
    enabled: true
    heading_deg: 0.0
    range_cm: 434.0
    rule_gait: 7
  - name: uv_right
    kind: ultraviolet
    enabled: false
    heading_deg: -90.0
    range_cm: 434.0
    rule_gait: 7
  - name: uv_rear
    kind: ultraviolet
    enabled: false
    heading_deg: 180.0
    range_cm: 434.0
    rule_gait: 7
  - name: uv_left
    kind: ultraviolet
    enabled: false
    heading_deg: 90.0
    range_cm: 434.0
    rule_gait: 7
  default_gait: 1
metadata:
  description: 'A hand-made example design: the forward UV sensor walks straight at
    the light, the default rule turns left on the spot until it sees it, and the two
    front tactile sensors turn away from what they touch. Evolved designs are written
    in this format as best_design.yaml.'
