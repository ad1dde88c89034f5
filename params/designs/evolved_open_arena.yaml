# Evolved by: scripts/evolve.sh -p environment_file:=params/environments/open_arena.yaml
#   -p generations:=150 -p seed:=2   (the run's validated_design.yaml)
# Used by the bridge tests and for a first rehearsal with the BS2 emulator.
design:
  sensors:
  - name: tactile_front_left
    kind: tactile
    enabled: true
    heading_deg: 145.546875
    range_cm: 0.0
    rule_gait: 6
  - name: tactile_front_right
    kind: tactile
    enabled: false
    heading_deg: 318.515625
    range_cm: 0.0
    rule_gait: 12
  - name: tactile_rear_right
    kind: tactile
    enabled: false
    heading_deg: 83.671875
    range_cm: 0.0
    rule_gait: 3
  - name: tactile_rear_left
    kind: tactile
    enabled: false
    heading_deg: 48.515625
    range_cm: 0.0
    rule_gait: 13
  - name: ir_front
    kind: infrared
    enabled: false
    heading_deg: 46.40625
    range_cm: 108.5
    rule_gait: 10
  - name: ir_right
    kind: infrared
    enabled: false
    heading_deg: 310.78125
    range_cm: 162.75
    rule_gait: 15
  - name: ir_rear
    kind: infrared
    enabled: false
    heading_deg: 213.75
    range_cm: 67.8125
    rule_gait: 0
  - name: ir_left
    kind: infrared
    enabled: false
    heading_deg: 53.4375
    range_cm: 40.6875
    rule_gait: 3
  - name: uv_front
    kind: ultraviolet
    enabled: true
    heading_deg: 332.578125
    range_cm: 27.125
    rule_gait: 10
  - name: uv_right
    kind: ultraviolet
    enabled: false
    heading_deg: 53.4375
    range_cm: 67.8125
    rule_gait: 3
  - name: uv_rear
    kind: ultraviolet
    enabled: true
    heading_deg: 336.796875
    range_cm: 244.125
    rule_gait: 10
  - name: uv_left
    kind: ultraviolet
    enabled: true
    heading_deg: 343.125
    range_cm: 257.6875
    rule_gait: 5
  default_gait: 0
metadata:
  run: open
  reached: 100
  starts: 100
  mean_steps: 32.74
  fitness_pct: 88.224
  environment: params/environments/open_arena.yaml
  rule_priority: lowest_index
