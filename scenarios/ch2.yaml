# Chapter 2 (Rajappa): momentum-based external wrench observer (K_I = 10, table 2.1) and
# disturbance-compensated near-hovering control. Every run flies the table-2.1 MK-Quadro; the
# "compensated" and "uncompensated" vehicles share gains, disturbances and the measurement noise.
_ch2_loop: &ch2_loop
  vehicle: !Preset {name: thesis_table_2_1}
  reference: !Hover {position_m: [0.0, 0.0, 1.0]}
  measurement: !SampledState {period_s: 0.008}
  observer: {period_s: 0.008, gains_per_s: [10.0, 10.0, 10.0, 10.0, 10.0, 10.0]}
  controller: !NearHover {compensate: true, gains: {period_s: 0.008}}
  disturbance_frame_sample_s: 0.008
_ch2_waypoints: &ch2_waypoints !Waypoints
  points_m: [[0, 0, 1], [2, 0, 2], [2, 2, 1], [0, 2, 2], [0, 0, 1]]
  v_max_mps: 0.5
  a_max_mps2: 0.5
  dwell_s: 2.0
  start_s: 5.0
_ch2_run: &ch2_run
  log_period_s: 0.008
  simulator_config: {integration_scheme: runge_kutta3, max_step_size: 0.008, accuracy: 1.0e-06,
                     use_error_control: true, target_realtime_rate: 0.0, publish_every_time_step: false}
_ch2_noise: &ch2_noise {position_m: 0.0005, attitude_rad: 0.002, velocity_mps: 0.005,
                        angular_velocity_radps: 0.005, seed: 7}

ch2_hover_constant_wind:
  <<: *ch2_run
  description: >-
    Hover at 1 m; F_ext = [1.38, 1.38, -0.42] N in H from t = 2 s. Thesis: max error 0.35 m -> 0.05 m,
    settling > 4 s -> < 1 s.
  thesis: "2.5.1"
  duration_s: 10.0
  vehicles:
    compensated: &hover_constant_wind
      <<: *ch2_loop
      disturbances:
        - !WrenchStep {t_start_s: 2.0, force_N: [1.38, 1.38, -0.42], frame: H}
    uncompensated:
      <<: *hover_constant_wind
      controller: !NearHover {compensate: false, gains: {period_s: 0.008}}
  analysis: !NearHoverAnalysis {disturbance_start_s: 2.0}

ch2_hover_varying_wind:
  <<: *ch2_run
  description: >-
    Hover at 1 m; gusts with each H-axis force between 0 and 1.5 N from t = 2 s.
  thesis: "2.5.2"
  duration_s: 20.0
  vehicles:
    compensated: &hover_varying_wind
      <<: *ch2_loop
      disturbances:
        - !Gust {t_start_s: 2.0, min_force_N: [0.0, 0.0, 0.0], max_force_N: [1.5, 1.5, 1.5], frame: H, seed: 2}
    uncompensated:
      <<: *hover_varying_wind
      controller: !NearHover {compensate: false, gains: {period_s: 0.008}}
  analysis: !NearHoverAnalysis {disturbance_start_s: 2.0}

ch2_track_constant_wind:
  <<: *ch2_run
  description: >-
    Waypoints [0 0 1], [2 0 2], [2 2 1], [0 2 2], [0 0 1]; F_ext = [1.38, 1.38, -0.42] N in H from
    t = 38.5 s. Thesis: error > 0.5 m -> < 0.05 m.
  thesis: "2.5.3"
  duration_s: 60.0
  vehicles:
    compensated: &track_constant_wind
      <<: *ch2_loop
      reference: *ch2_waypoints
      disturbances:
        - !WrenchStep {t_start_s: 38.5, force_N: [1.38, 1.38, -0.42], frame: H}
    uncompensated:
      <<: *track_constant_wind
      controller: !NearHover {compensate: false, gains: {period_s: 0.008}}
  analysis: !NearHoverAnalysis {disturbance_start_s: 38.5}

ch2_track_varying_wind:
  <<: *ch2_run
  description: >-
    The 2.5.3 waypoints under gusts (0..1.5 N per H axis) from t = 38.5 s. Thesis: error > 0.4 m -> < 0.05 m.
  thesis: "2.5.4"
  duration_s: 60.0
  vehicles:
    compensated: &track_varying_wind
      <<: *ch2_loop
      reference: *ch2_waypoints
      disturbances:
        - !Gust {t_start_s: 38.5, min_force_N: [0.0, 0.0, 0.0], max_force_N: [1.5, 1.5, 1.5], frame: H, seed: 4}
    uncompensated:
      <<: *track_varying_wind
      controller: !NearHover {compensate: false, gains: {period_s: 0.008}}
  analysis: !NearHoverAnalysis {disturbance_start_s: 38.5}

ch2_force_experiment:
  <<: *ch2_run
  description: >-
    Sec 2.6.1 in simulation with measurement noise: suspended weights give -Z_H totals of 0.85, 2.17,
    4.35 N from 35, 46, 57 s, back to 2.17 N at 69 s (222 g removed); then totals of 0.22, 1.19, 2.53 N
    at azimuth -60 deg in the X_H Y_H plane from 97, 107, 119 s, removed in the same order at 131,
    141, 151 s (the thesis gives no removal times).
  thesis: "2.6.1"
  duration_s: 160.0
  vehicles:
    compensated:
      <<: *ch2_loop
      measurement: !SampledState {period_s: 0.008, noise: *ch2_noise}
      disturbances:
        - !WrenchStep {t_start_s: 35, t_end_s: 46, force_N: [0.0000, 0.0000, -0.8500], frame: H}
        - !WrenchStep {t_start_s: 46, t_end_s: 57, force_N: [0.0000, 0.0000, -2.1700], frame: H}
        - !WrenchStep {t_start_s: 57, t_end_s: 69, force_N: [0.0000, 0.0000, -4.3500], frame: H}
        - !WrenchStep {t_start_s: 69, t_end_s: 160.0, force_N: [0.0000, 0.0000, -2.1700], frame: H}
        - !WrenchStep {t_start_s: 97, t_end_s: 107, force_N: [0.1100, -0.1905, 0.0000], frame: H}
        - !WrenchStep {t_start_s: 107, t_end_s: 119, force_N: [0.5950, -1.0306, 0.0000], frame: H}
        - !WrenchStep {t_start_s: 119, t_end_s: 131, force_N: [1.2650, -2.1910, 0.0000], frame: H}
        - !WrenchStep {t_start_s: 131, t_end_s: 141, force_N: [1.1550, -2.0005, 0.0000], frame: H}
        - !WrenchStep {t_start_s: 141, t_end_s: 151, force_N: [0.6700, -1.1605, 0.0000], frame: H}
  analysis: !NearHoverAnalysis {disturbance_start_s: 35.0}

ch2_torque_experiment:
  <<: *ch2_run
  description: >-
    Sec 2.6.2 in simulation with measurement noise: 27 g hung 0.375 m out along -Y_B (tau_x = 0.099 N m,
    with its 0.265 N weight) over 10-30 s, then pulled along +X_H at the same point (tau_z = 0.099 N m,
    0.265 N along X_H) over 40-60 s.
  thesis: "2.6.2"
  duration_s: 70.0
  vehicles:
    compensated:
      <<: *ch2_loop
      measurement: !SampledState {period_s: 0.008, noise: *ch2_noise}
      disturbances:
        - !WrenchStep {t_start_s: 10, t_end_s: 30, force_N: [0.0000, 0.0000, -0.2649], frame: H, point_B_m: [0, -0.375, 0]}
        - !WrenchStep {t_start_s: 40, t_end_s: 60, force_N: [0.2649, 0.0000, 0.0000], frame: H, point_B_m: [0, -0.375, 0]}
  analysis: !NearHoverAnalysis {disturbance_start_s: 10.0}
