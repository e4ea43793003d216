stage: distill
profile: full
seed: 2
num_envs: 32
timestep: 4
threads: 1
checkpoint: campaigns/event_snn/pretrained_1000000.pt
resume: false
terrain:
  types:
  - gap
  - step
  - hurdle
  - hurdle
  - parkour
  - parkour
  - parkour
  - flat
  columns_per_type: 4
  num_levels: 10
  length: 18.0
  width: 4.0
  start_platform: 2.5
  num_goals: 8
  seed: 0
  resolution: 0.05
  border: 3.0
  roughness:
  - 0.0
  - 0.0
  roughness_tile: 0.5
  pit_depth:
  - 0.2
  - 1.0
  gap_width:
  - 0.1
  - 0.8
  gap_platform:
  - 0.8
  - 1.5
  step_height:
  - 0.1
  - 0.45
  step_length:
  - 0.8
  - 1.5
  hurdle_height_lo:
  - 0.1
  - 0.2
  hurdle_height_hi:
  - 0.15
  - 0.4
  hurdle_thickness:
  - 0.1
  - 0.4
  hurdle_spacing:
  - 1.2
  - 2.2
  stone_length_lo:
  - 0.9
  - 0.6
  stone_length_hi:
  - 1.0
  - 0.8
  stone_gap_lo:
  - -0.1
  - -0.1
  stone_gap_hi:
  - 0.1
  - 0.4
  stone_y_lo:
  - 0.2
  - 0.2
  stone_y_hi:
  - 0.3
  - 0.4
  stone_incline:
  - 0.0
  - 0.25
  stone_width: 1.0
robot:
  name: go1
  mjcf: go1.xml
  kp: 40.0
  kd: 1.0
  action_scale: 0.25
  action_clip: 4.8
  torque_limits:
  - 23.7
  - 23.7
  - 35.55
  velocity_limits:
  - 30.1
  - 30.1
  - 20.06
  default_hip:
  - -0.1
  - 0.1
  - -0.1
  - 0.1
  default_thigh:
  - 0.8
  - 0.8
  - 1.0
  - 1.0
  default_calf:
  - -1.5
  - -1.5
  - -1.5
  - -1.5
  spawn_height: 0.32
  foot_friction: 1.0
  penalised_contact_bodies:
  - trunk
  - thigh
  - calf
  - hip
sim:
  dt: 0.005
  decimation: 4
  episode_length_s: 20.0
  nthread: 1
  unstable_velocity: 500.0
  exact_motor_energy: false
env:
  commands:
    speed_range:
    - 0.0
    - 1.5
    zero_below: 0.2
    fixed_speed: null
    goal_radius: 0.2
    pass_goal_line: true
  rewards:
    tracking_goal_vel: 1.5
    tracking_yaw: 0.5
    lin_vel_z: -1.0
    ang_vel_xy: -0.05
    orientation: -1.0
    dof_acc: -2.5e-07
    collision: -1.0
    action_rate: -0.1
    delta_torques: -1.0e-07
    torques: -1.0e-05
    hip_pos: -0.5
    dof_error: -0.04
    feet_stumble: -1.0
    feet_edge: -1.0
    only_positive: true
  curriculum:
    enabled: false
    max_init_level: 6
    min_init_level: 0
    promote_fraction: 0.8
    demote_fraction: 0.4
    fixed_level: -1
    rehearsal_fraction: 0.15
    resample: true
  randomization:
    friction:
    - 0.4
    - 1.25
    added_mass:
    - 0.0
    - 3.0
    motor_strength:
    - 0.8
    - 1.2
    push_interval_s: 8.0
    push_velocity: 0.5
    action_delay: false
  observations:
    ang_vel_scale: 0.25
    dof_vel_scale: 0.05
    lin_vel_scale: 2.0
    scandot_x:
    - -0.45
    - 1.2
    - 12.0
    scandot_y:
    - -0.75
    - 0.75
    - 11.0
    scandot_offset: 0.3
    scandot_ceiling: 1.0
    clip: 100.0
  termination:
    max_roll_pitch: 1.5
    min_base_height: -0.25
    trunk_contact: true
    stall_s: 4.0
    stall_distance: 0.3
  odometry:
    scale_noise: 0.05
    noise: 0.05
  scan_noise:
    episode_fraction: 0.0
    shift_m:
    - -0.1
    - 0.1
    blur_cells:
    - 0.0
    - 1.0
    gain:
    - 0.5
    - 1.0
    std: 0.03
    model: ''
  spawn_xy_noise: 0.2
  spawn_yaw_noise: 0.3
sensors:
  depth: false
  events: false
  event_bins: 0
  camera:
    width: 87
    height: 58
    render_width: 106
    render_height: 60
    crop_columns: 4
    crop_bottom_rows: 2
    hfov_deg: 87.0
    mount:
    - 0.27
    - 0.0
    - 0.03
    mount_noise: 0.01
    pitch_deg: 25.0
    pitch_noise_deg: 5.0
    max_depth: 2.0
    period_steps: 5
  shading:
    sun_elevation_deg: 50.0
    sun_azimuth_deg: 30.0
    ambient: 0.35
    sky: 0.9
    albedo_min: 0.15
    albedo_max: 0.85
    coarse_cell: 0.25
    fine_cell: 0.06
    seed: 0
  event_camera:
    model: linearized
    threshold_pos: 0.3
    threshold_neg: 0.3
    threshold_sigma: 0.03
    refractory_s: 0.0005
    log_eps: 0.0001
    dynamic_range_db: 120.0
    full_scale: 100.0
    internal_period_steps: 1
    window_s: 0.1
    seed: 0
lighting:
  name: randomized
  illumination: 1.0
  speed_scale: 1.0
  shot_noise_hz: 0.001
  leak_hz: 0.01
  exposure_reference: 1.0
  depth_dynamic_range_db: 60.0
  glare_dropout: 0.9
  dark_dropout: 0.9
  depth_noise: 0.005
  exposure_s: 0.0
  illumination_range:
  - 0.003
  - 30.0
  shot_noise_hz_range:
  - 0.001
  - 5.0
  leak_hz_range:
  - 0.01
  - 0.1
  noise_follows_light: false
record:
  mcap: true
  rerun: true
  robots: 1
  flush_every: 50
  every_steps: 1
  every_iterations: 100
  steps: 250
teacher: models/teacher/model.pt
teacher_training:
  iterations: 3000
  num_steps_per_env: 24
  save_interval: 20
  actor_hidden:
  - 512
  - 256
  - 128
  critic_hidden:
  - 512
  - 256
  - 128
  activation: elu
  init_noise_std: 0.5
  max_noise_std: 0.6
  obs_normalization: true
  ppo:
    learning_rate: 0.0002
    schedule: adaptive
    desired_kl: 0.01
    clip_param: 0.2
    entropy_coef: 0.01
    num_learning_epochs: 2
    num_mini_batches: 4
    gamma: 0.99
    lam: 0.95
    value_loss_coef: 1.0
    max_grad_norm: 1.0
    use_clipped_value_loss: true
student:
  name: event_snn
  encoder: cnn
  input: events
  input_coding: time_bins
  spiking: true
  feature_dim: 32
  encoder_motion: false
  hidden: 512
  latent_dim: 132
  actor_hidden:
  - 512
  - 256
  - 128
  yaw_weight: 1.0
  scan_weight: 1.0
  heading: true
  goal_bearing: true
  scan_memory: true
  memory_frames: 20
  memory_radius: 0.05
  memory_prior: 0.1
  memory_decay: 1.0
  memory_answer_share: 0.0
  scan_raised_class: true
neuron:
  kind: if
  v_threshold: 1.0
  v_reset: 0.0
  soft_reset: false
  beta: 0.5
  gamma: 0.5
  surrogate: sigmoid
  surrogate_alpha: 4.0
  detach_reset: true
distill:
  warmup_iterations: 100
  dagger_iterations: 400
  mixing_iterations: 200
  num_steps_per_env: 24
  learning_rate: 0.001
  max_grad_norm: 1.0
  actor_updates: 8
  actor_buffer: 100
  actor_own_inputs: true
  actor_teacher_inputs: true
  vision_updates: 4
  vision_batch: 128
  vision_buffer: 300
  end_to_end: false
  scan_raised_weight: 5.0
  scan_raised_height: 0.08
  raised_class_weight: 0.02
  save_interval: 20
  average_fraction: 0.2
  model_memory:
    memory_frames: null
    memory_radius: null
    memory_prior: null
    memory_decay: 0.8
    memory_answer_share: 0.5
  pretrain_frames: 400000
  pretrain_reuse: 2.0
  pretrain_ring: 131072
  pretrain_holdout: 16384
  pretrain_holdout_seed: 3000
  pretrain_report_every: 50000
  pretrain_milestones: []
  pretrain_save_minutes: 5.0
  pretrain_learning_rate: 0.003
  pretrain_firing_rate: 0.1
  pretrain_mirror: true
  pretrain_depth_weight: 0.0
  actor_pretrain_iterations: 200
  actor_pretrain_envs: 256
  actor_pretrain_mixing: 40
  actor_pretrain_updates: 8
  actor_pretrain_batch: 2048
  actor_pretrain_buffer: 40
pipeline:
  train: none
  students:
  - event_snn
  - event_ann
  - depth_ann
  lightings:
  - normal
  - overexposed
  - underexposed
  - high_speed
  robustness:
  - event_snn
  - event_ann
  - depth_ann
  episodes: 16
  jobs: 2
  stage_overrides: []
evaluate:
  policy: teacher
  level: 3
  episodes: 32
  speed: 1.0
  terrain_seed: 1000
  layouts: 4
  student_memory:
    memory_frames: null
    memory_radius: null
    memory_prior: null
    memory_decay: null
    memory_answer_share: null
  student_oracle: none
  student_actor: student
