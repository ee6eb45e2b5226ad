# Thesis chapter 2 (Rajappa): momentum-based external wrench observer (K_I = 10, table 2.1) and
# disturbance-compensated near-hovering control. Every run uses the table-2.1 MK-Quadro; "compensated"
# and "uncompensated" runs share gains and disturbances.
ch2_hover_constant_wind:
  builder: ch2_near_hover
  description: >-
    Sec 2.5.1: hover at 1 m; F_ext = [1.38, 1.38, -0.42] N in H from t = 2 s. Thesis: max error
    0.35 m -> 0.05 m, settling > 4 s -> < 1 s.
  config:
    duration_s: 10.0
    disturbance_start_s: 2.0
    wind_steps:
      - {t_start_s: 2.0, force_N: [1.38, 1.38, -0.42], frame: H}
ch2_hover_varying_wind:
  builder: ch2_near_hover
  description: >-
    Sec 2.5.2: hover at 1 m; gusts with each H-axis force between 0 and 1.5 N from t = 2 s.
  config:
    duration_s: 20.0
    disturbance_start_s: 2.0
    gust: {t_start_s: 2.0, min_force_N: [0.0, 0.0, 0.0], max_force_N: [1.5, 1.5, 1.5], frame: H, seed: 2}
ch2_track_constant_wind:
  builder: ch2_near_hover
  description: >-
    Sec 2.5.3: waypoints [0 0 1], [2 0 2], [2 2 1], [0 2 2], [0 0 1]; F_ext = [1.38, 1.38, -0.42] N in H
    from t = 38.5 s. Thesis: error > 0.5 m -> < 0.05 m.
  config:
    duration_s: 60.0
    waypoints_m: [0, 0, 1,  2, 0, 2,  2, 2, 1,  0, 2, 2,  0, 0, 1]
    disturbance_start_s: 38.5
    wind_steps:
      - {t_start_s: 38.5, force_N: [1.38, 1.38, -0.42], frame: H}
ch2_track_varying_wind:
  builder: ch2_near_hover
  description: >-
    Sec 2.5.4: the 2.5.3 waypoints under gusts (0..1.5 N per H axis) from t = 38.5 s. Thesis: error
    > 0.4 m -> < 0.05 m.
  config:
    duration_s: 60.0
    waypoints_m: [0, 0, 1,  2, 0, 2,  2, 2, 1,  0, 2, 2,  0, 0, 1]
    disturbance_start_s: 38.5
    gust: {t_start_s: 38.5, min_force_N: [0.0, 0.0, 0.0], max_force_N: [1.5, 1.5, 1.5], frame: H, seed: 4}
ch2_force_experiment:
  builder: ch2_near_hover
  description: >-
    Sec 2.6.1 in simulation with measurement noise: suspended weights give -Z_H totals of 0.85, 2.17,
    4.35 N from 35, 46, 57 s, back to 2.17 N at 69 s (222 g removed); then totals of 0.22, 1.19, 2.53 N
    at azimuth -60 deg in the X_H Y_H plane from 97, 107, 119 s, removed in the same order at 131,
    141, 151 s (the thesis gives no removal times).
  config:
    duration_s: 160.0
    controllers: [compensated]
    disturbance_start_s: 35.0
    noise: {position_m: 0.0005, attitude_rad: 0.002, velocity_mps: 0.005, angular_velocity_radps: 0.005, seed: 7}
    wind_steps:
      - {t_start_s: 35, t_end_s: 46, force_N: [0.0000, 0.0000, -0.8500], frame: H}
      - {t_start_s: 46, t_end_s: 57, force_N: [0.0000, 0.0000, -2.1700], frame: H}
      - {t_start_s: 57, t_end_s: 69, force_N: [0.0000, 0.0000, -4.3500], frame: H}
      - {t_start_s: 69, t_end_s: 160.0, force_N: [0.0000, 0.0000, -2.1700], frame: H}
      - {t_start_s: 97, t_end_s: 107, force_N: [0.1100, -0.1905, 0.0000], frame: H}
      - {t_start_s: 107, t_end_s: 119, force_N: [0.5950, -1.0306, 0.0000], frame: H}
      - {t_start_s: 119, t_end_s: 131, force_N: [1.2650, -2.1910, 0.0000], frame: H}
      - {t_start_s: 131, t_end_s: 141, force_N: [1.1550, -2.0005, 0.0000], frame: H}
      - {t_start_s: 141, t_end_s: 151, force_N: [0.6700, -1.1605, 0.0000], frame: H}
ch2_torque_experiment:
  builder: ch2_near_hover
  description: >-
    Sec 2.6.2 in simulation with measurement noise: 27 g hung 0.375 m out along -Y_B (tau_x = 0.099 N m,
    with its 0.265 N weight) over 10-30 s, then pulled along +X_H at the same point (tau_z = 0.099 N m,
    0.265 N along X_H) over 40-60 s.
  config:
    duration_s: 70.0
    controllers: [compensated]
    disturbance_start_s: 10.0
    noise: {position_m: 0.0005, attitude_rad: 0.002, velocity_mps: 0.005, angular_velocity_radps: 0.005, seed: 7}
    wind_steps:
      - {t_start_s: 10, t_end_s: 30, force_N: [0.0000, 0.0000, -0.2649], frame: H, point_B_m: [0, -0.375, 0]}
      - {t_start_s: 40, t_end_s: 60, force_N: [0.2649, 0.0000, 0.0000], frame: H, point_B_m: [0, -0.375, 0]}
