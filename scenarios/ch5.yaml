# Chapter 5 (Rajappa): the fully actuated tilted-propeller hexarotor (sec 5.4.2, 5.5, 5.7) under exact
# feedback linearisation (5.17)-(5.23). The sec 5.5 vehicle is table 5.2's mass, inertia, k_f, k_m with
# L = 0.4 m (the thesis prints none). The thesis' sec 5.5 tilts cannot hold those trajectories with u >= 0
# (rotors 3 and 6 need negative omega^2), so the thesis-tilt scenarios lift the rotor bounds and report every
# command outside [0, u_max]; the _feasible ones fly the least-effort tilts with the bounds enforced.
# Angles are radians written as the exact floats of numpy.deg2rad / math.radians of the thesis' degrees.
_ch5_run: &ch5_run
  log_period_s: 0.01
  simulator_config: {integration_scheme: runge_kutta3, max_step_size: 0.001, accuracy: 1.0e-08,
                     use_error_control: true, target_realtime_rate: 0.0, publish_every_time_step: false}
  analysis: !TrackingAnalysis {vehicle: hexarotor}

# Sec 5.5.1: hold p = 0, reorient to roll -12, pitch 12, yaw 15 deg, R_d = Rx Ry Rz (XYZ), Euler rates
# <= 5 deg/s, accelerations <= 2.5 deg/s^2.
_sec_5_5_1: &sec_5_5_1 !Waypoints
  points_m: [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]
  rpys_rad: [[0.0, 0.0, 0.0], [-0.20943951023931956, 0.20943951023931956, 0.2617993877991494]]
  rate_max_radps: 0.08726646259971647
  accel_max_radps2: 0.04363323129985824
  euler_order: XYZ
# Sec 5.5.2: the seven 6-DoF vertices V1..V7 rest to rest, 0.3 m/s, 0.2 m/s^2, 15 deg/s, 5 deg/s^2 (ZYX).
_sec_5_5_2: &sec_5_5_2 !Waypoints
  points_m: [[0, 0, 0], [2, 0, 0], [2, 3, 0], [2, 3, 1], [2, 0, 1], [2, 0, 0], [0, 0, 0]]
  rpys_rad: [[0.0, 0.0, 0.0], [-0.3141592653589793, 0.0, 0.0], [-0.3141592653589793, 0.20943951023931956, 0.0],
             [-0.3141592653589793, 0.20943951023931956, 0.15707963267948966],
             [-0.3141592653589793, 0.20943951023931956, 0.0], [-0.3141592653589793, 0.0, 0.0], [0.0, 0.0, 0.0]]
  v_max_mps: 0.3
  a_max_mps2: 0.2
  rate_max_radps: 0.2617993877991494
  accel_max_radps2: 0.08726646259971647

# The sec 5.5 loop: noise-free state, controller at 1 kHz; body-frame loads read a 1 kHz attitude sample.
_sec_5_5_loop: &sec_5_5_loop
  measurement: !TrueState {}
  controller: !FeedbackLinearization {period_s: 0.001}
  disturbance_frame_sample_s: 0.001
_sec_5_5_1_loop: &sec_5_5_1_loop
  <<: *sec_5_5_loop
  reference: *sec_5_5_1
  disturbances:
    - !WrenchStep {t_start_s: 4.0, t_end_s: 9.0, force_N: [4.0, 2.0, 1.0], frame: B}
    - !WrenchStep {t_start_s: 12.0, t_end_s: 18.0, torque_Nm: [0.2, 0.175, 0.15], frame: B}
_sec_5_5_2_loop: &sec_5_5_2_loop
  <<: *sec_5_5_loop
  reference: *sec_5_5_2

# Sec 5.7 in simulation: the table 5.2 prototype and its gains, noisy state measurement at 100 Hz.
_prototype_loop: &prototype_loop
  vehicle: !TiltedHexarotor {base: table_5_2, alpha_deg: 25.0, beta_deg: 15.0, tilt_source: given}
  controller: !FeedbackLinearization
    period_s: 0.001
    gains: {k_p1: [8, 8, 5], k_p2: [10, 10, 10], k_p3: [1, 1, 2], k_r1: [14, 16, 12],
            k_r2: [30, 37, 20], k_r3: [4, 8, 5]}
  disturbance_frame_sample_s: 0.001
_prototype_noise: &prototype_noise {position_m: 0.002, attitude_rad: 0.002, velocity_mps: 0.01,
                                    angular_velocity_radps: 0.01}

ch5_reorient_hover:
  <<: *ch5_run
  description: >-
    Sec 5.5.1 with the thesis' tilts (13.6, 10.6 deg) and the rotor bounds lifted: hold p = 0 while
    reorienting to roll -12, pitch 12, yaw 15 deg (XYZ); force [4, 2, 1] N (B) during 4-9 s, torque
    [0.2, 0.175, 0.15] N m (B) during 12-18 s; controller at 1 kHz.
  thesis: "5.5.1"
  duration_s: 25.0
  vehicles:
    hexarotor:
      <<: *sec_5_5_1_loop
      vehicle: !TiltedHexarotor {base: sec_5_5, alpha_deg: 13.6, beta_deg: 10.6, tilt_source: given,
                                 lift_rotor_bounds: true}

ch5_reorient_hover_feasible:
  <<: *ch5_run
  description: >-
    Sec 5.5.1 flown with the least-effort configuration-(b) tilts for this trajectory and its
    disturbances, rotor bounds enforced (u >= 10 % of the hover share).
  thesis: "5.5.1"
  duration_s: 25.0
  vehicles:
    hexarotor:
      <<: *sec_5_5_1_loop
      vehicle: !TiltedHexarotor {base: sec_5_5, alpha_deg: 13.6, beta_deg: 10.6, tilt_source: optimized,
                                 lift_rotor_bounds: false, optimizer_margin: 0.1,
                                 optimizer_sample_period_s: 0.25}

ch5_6dof_square:
  <<: *ch5_run
  description: >-
    Sec 5.5.2 with the thesis' tilts (26.5, 19 deg), rotor bounds lifted: V1..V7 rest-to-rest at
    0.3 m/s, 0.2 m/s^2, 15 deg/s, 5 deg/s^2.
  thesis: "5.5.2"
  duration_s: 100.0
  vehicles:
    hexarotor:
      <<: *sec_5_5_2_loop
      vehicle: !TiltedHexarotor {base: sec_5_5, alpha_deg: 26.5, beta_deg: 19.0, tilt_source: given,
                                 lift_rotor_bounds: true}

ch5_6dof_square_feasible:
  <<: *ch5_run
  description: >-
    Sec 5.5.2 flown with the least-effort configuration-(b) tilts for this trajectory, rotor bounds
    enforced.
  thesis: "5.5.2"
  duration_s: 100.0
  vehicles:
    hexarotor:
      <<: *sec_5_5_2_loop
      vehicle: !TiltedHexarotor {base: sec_5_5, alpha_deg: 26.5, beta_deg: 19.0, tilt_source: optimized,
                                 lift_rotor_bounds: false, optimizer_margin: 0.1,
                                 optimizer_sample_period_s: 0.25}

ch5_prototype_hover_reorient:
  <<: *ch5_run
  description: >-
    Sec 5.7.1 (Fig. 5.12) in simulation: table 5.2 vehicle and gains, hover at 1 m, roll 12 deg at 20 s,
    pitch -12 deg at 25 s, yaw -30 deg at 30 s and back, noisy state measurement at 100 Hz.
  thesis: "5.7.1"
  duration_s: 30.0
  vehicles:
    hexarotor:
      <<: *prototype_loop
      reference: !Waypoints
        points_m: [[0.0, 0.0, 1.0], [0.0, 0.0, 1.0], [0.0, 0.0, 1.0], [0.0, 0.0, 1.0], [0.0, 0.0, 1.0]]
        rpys_rad: [[0, 0, 0], [0.20943951023931956, 0, 0], [0.20943951023931956, -0.20943951023931956, 0],
                   [0.20943951023931956, -0.20943951023931956, -0.5235987755982988], [0, 0, 0]]
        rate_max_radps: 0.2617993877991494
        accel_max_radps2: 0.17453292519943295
        dwell_s: 2.0
        start_s: 2.0
      measurement: !SampledState {period_s: 0.01, noise: {<<: *prototype_noise, seed: 5}}

ch5_prototype_6dof:
  <<: *ch5_run
  description: >-
    Sec 5.7.2 (Fig. 5.13) in simulation: table 5.2 vehicle and gains, roll 0.2 rad, x/y move, then pitch
    and yaw while flying back (6-DoF), noisy state measurement at 100 Hz.
  thesis: "5.7.2"
  duration_s: 35.0
  vehicles:
    hexarotor:
      <<: *prototype_loop
      reference: !Waypoints
        points_m: [[0, 0, 1], [0, 0, 1], [1, -1, 1], [0, 0, 1.5], [0, 0, 1]]
        rpys_rad: [[0, 0, 0], [0.2, 0, 0], [0.2, 0, 0], [0.2, -0.2, -0.52], [0, 0, 0]]
        v_max_mps: 0.5
        a_max_mps2: 0.3
        rate_max_radps: 0.2617993877991494
        accel_max_radps2: 0.17453292519943295
        dwell_s: 2.0
        start_s: 2.0
      measurement: !SampledState {period_s: 0.01, noise: {<<: *prototype_noise, seed: 6}}

ch5_tilt_sweep:
  description: >-
    Sec 5.4.2: det Jbar map (Fig. 5.6), sign patterns ranked on the 5.5.1 trajectory (table 5.1),
    roll = pitch sinusoid sweep up to 22.5 deg (Fig. 5.7) and its objective landscape (Fig. 5.8).
    No simulation: the analysis runs the optimisations.
  thesis: "5.4.2"
  vehicles: {}
  analysis: !TiltDesignStudy
    base: sec_5_5
    max_amplitude_deg: 22.5
    num_steps: 6
    sinusoid_period_s: 5.0
    resolution: {sweep_samples: 41, ranking_samples: 60, grid_size: 41}
