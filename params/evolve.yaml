# The paper's experiment for one environment (Parker & Nathan): 256 individuals,
# 512 generations, 3 trials of 300 steps. Run it with
#   scripts/evolve.sh                      (does the set-up when missing)
#   ros2 run servobot_ga coordinator --ros-args --params-file params/evolve.yaml
# Every value here can be overridden: --ros-args -p generations:=50 -p run_name:=quick
coordinator:
  ros__parameters:
    environment_file: params/environments/central_mountain.yaml
    gaits_file: params/gaits.yaml
    sensor_base_file: params/sensor_base.yaml
    output_dir: results
    run_name: ""             # empty: <environment>_seed<seed>
    resume: false
    seed: 1
    # GA (paper values)
    population_size: 256
    generations: 512
    elitism: 1
    crossover_rate: 1.0      # paper: unstated (every pair is crossed)
    rule_mutation_rate: 0.01
    mutation_rate_after_success: 0.01
    mutation_rate_before_success: 0.06
    # trials and fitness (paper values; the paper leaves goal_bonus, trial_combine
    # and rule_priority unstated: these are this project's defaults)
    trials: 3
    max_steps: 300
    sensor_off_weight: 50.0
    time_weight: 50.0
    goal_bonus: 0.0
    distance_weight: 20.0
    failure_reference_cm: 424.0
    trial_combine: mean
    rule_priority: lowest_index
    # a step that would collide: slide (pushed out of the contact, keeping the motion
    # along it and the turn), turn_in_place or reject; the paper: the robot "can work
    # its way free of the obstacle" (README, Motion)
    collision_response: slide
    # distribution
    local_workers: 2         # 0: use only workers already running on the ROS domain
    evaluate_here: false     # true: the coordinator scores a share too (local_workers = cores - 1)
    min_workers: 0           # wait for this many workers before the first generation
    request_timeout_s: 10.0
    no_worker_timeout_s: 60.0
    batches_per_worker: 1    # requests per worker and generation: its share (n / workers x its speed) in 1
    min_chunk_designs: 8     # ... each at least 8 designs
    verify_fraction: 0.02    # share of answers re-evaluated on a second worker
    worker_group: ""         # service namespace of the workers to use ("" = root)
    checkpoint_every: 10
    progress_period_s: 1.0   # progress lines and best_design.yaml at most this often
    plot_every: 50
    # beyond the paper: after the last generation, assess its 10 best distinct designs
    # (by fitness) from 100 fresh starts each and write the most reliable as validated_design.yaml
    validation_top: 10
    validation_starts: 100
    # beyond the paper: rules on pairs of sensors (0 = the paper's 13-rule controller)
    pair_rules: 0
