# Chapter 5: fully actuated tilted-propeller hexarotor (thesis sec 5.4.2, 5.5, 5.7).
# The sec 5.5 vehicle is table 5.2's mass, inertia, k_f, k_m with L = 0.4 m (the thesis prints none).
ch5_reorient_hover:
  builder: ch5_tracking
  description: >-
    Sec 5.5.1 with the thesis' tilts (13.6, 10.6 deg) and the rotor lower bound lifted: hold p = 0 while
    reorienting to roll -12, pitch 12, yaw 15 deg (XYZ); force [4, 2, 1] N (B) during 4-9 s, torque
    [0.2, 0.175, 0.15] N m (B) during 12-18 s; controller at 1 kHz.
  config:
    duration_s: 25.0
    trajectory: sec_5_5_1
    vehicle: {preset: sec_5_5, alpha_deg: 13.6, beta_deg: 10.6, tilt_source: given,
              lift_rotor_bounds: true}
    controller_period_s: 0.001
    disturbances:
      - {t_start_s: 4.0, t_end_s: 9.0, force_N: [4.0, 2.0, 1.0], frame: B}
      - {t_start_s: 12.0, t_end_s: 18.0, torque_Nm: [0.2, 0.175, 0.15], frame: B}
ch5_reorient_hover_feasible:
  builder: ch5_tracking
  description: >-
    Sec 5.5.1 flown with the least-effort configuration-(b) tilts for this trajectory and its
    disturbances, rotor bounds enforced (u >= 10 % of the hover share).
  config:
    duration_s: 25.0
    trajectory: sec_5_5_1
    vehicle: {preset: sec_5_5, alpha_deg: 13.6, beta_deg: 10.6, tilt_source: optimized,
              lift_rotor_bounds: false}
    controller_period_s: 0.001
    disturbances:
      - {t_start_s: 4.0, t_end_s: 9.0, force_N: [4.0, 2.0, 1.0], frame: B}
      - {t_start_s: 12.0, t_end_s: 18.0, torque_Nm: [0.2, 0.175, 0.15], frame: B}
ch5_6dof_square:
  builder: ch5_tracking
  description: >-
    Sec 5.5.2 with the thesis' tilts (26.5, 19 deg), rotor lower bound lifted: V1..V7 rest-to-rest at
    0.3 m/s, 0.2 m/s^2, 15 deg/s, 5 deg/s^2.
  config:
    duration_s: 100.0
    trajectory: sec_5_5_2
    vehicle: {preset: sec_5_5, alpha_deg: 26.5, beta_deg: 19.0, tilt_source: given,
              lift_rotor_bounds: true}
    controller_period_s: 0.001
ch5_6dof_square_feasible:
  builder: ch5_tracking
  description: >-
    Sec 5.5.2 flown with the least-effort configuration-(b) tilts for this trajectory, rotor bounds
    enforced.
  config:
    duration_s: 100.0
    trajectory: sec_5_5_2
    vehicle: {preset: sec_5_5, alpha_deg: 26.5, beta_deg: 19.0, tilt_source: optimized,
              lift_rotor_bounds: false}
    controller_period_s: 0.001
ch5_prototype_hover_reorient:
  builder: ch5_tracking
  description: >-
    Sec 5.7.1 (Fig. 5.12) in simulation: table 5.2 vehicle and gains, hover at 1 m, roll 12, pitch -12,
    yaw -30 deg and back, noisy state measurement at 100 Hz.
  config:
    duration_s: 30.0
    trajectory: sec_5_7_1
    vehicle: {preset: table_5_2, alpha_deg: 25.0, beta_deg: 15.0, tilt_source: given}
    gains: {k_p1: [8, 8, 5], k_p2: [10, 10, 10], k_p3: [1, 1, 2], k_r1: [14, 16, 12],
            k_r2: [30, 37, 20], k_r3: [4, 8, 5]}
    controller_period_s: 0.001
    noise: {position_m: 0.002, attitude_rad: 0.002, velocity_mps: 0.01, angular_velocity_radps: 0.01,
            seed: 5}
    measurement_period_s: 0.01
ch5_prototype_6dof:
  builder: ch5_tracking
  description: >-
    Sec 5.7.2 (Fig. 5.13) in simulation: table 5.2 vehicle and gains, roll, x/y move, then pitch and yaw
    while flying (6-DoF), noisy state measurement at 100 Hz.
  config:
    duration_s: 35.0
    trajectory: sec_5_7_2
    vehicle: {preset: table_5_2, alpha_deg: 25.0, beta_deg: 15.0, tilt_source: given}
    gains: {k_p1: [8, 8, 5], k_p2: [10, 10, 10], k_p3: [1, 1, 2], k_r1: [14, 16, 12],
            k_r2: [30, 37, 20], k_r3: [4, 8, 5]}
    controller_period_s: 0.001
    noise: {position_m: 0.002, attitude_rad: 0.002, velocity_mps: 0.01, angular_velocity_radps: 0.01,
            seed: 6}
    measurement_period_s: 0.01
ch5_tilt_sweep:
  builder: ch5_tilt_sweep
  description: >-
    Sec 5.4.2: det Jbar map (Fig. 5.6), sign patterns ranked on the 5.5.1 trajectory (table 5.1),
    roll = pitch sinusoid sweep up to 22.5 deg (Fig. 5.7) and its objective landscape (Fig. 5.8).
  config:
    max_amplitude_deg: 22.5
    num_steps: 6
    sinusoid_period_s: 5.0
