# Chapter 6: human-UAV physical interaction with the fully actuated hexarotor (thesis sec 6.4, table 6.1).
ch6_hri_fully_actuated:
  builder: ch6_hri
  description: >-
    Sec 6.4.1 (Figs. 6.5, 6.6): table-6.1 hexarotor under the fully actuated ASTC, hovering at z = 1 m;
    at t = 2 s a new hover pose p = [4, 3, 1] m, Theta = [0.1, 0.2, 0.3] rad; interaction force
    [3, 4, 5] N (B) during 10-15 s, torque [0.1, 0.15, 0.2] N m (B) during 20-23 s, both during 30-33 s;
    admittance M = D = 1, S = 0 for force and torque; observer K = 5; T_e = 1 ms.
  config:
    duration_s: 40.0
    reference: {start_p_m: [0.0, 0.0, 1.0], goal_p_m: [4.0, 3.0, 1.0], goal_rpy_rad: [0.1, 0.2, 0.3],
                move_start_s: 2.0}
    interactions:
      - {t_start_s: 10.0, t_end_s: 15.0, force_N: [3.0, 4.0, 5.0], frame: B}
      - {t_start_s: 20.0, t_end_s: 23.0, torque_Nm: [0.1, 0.15, 0.2], frame: B}
      - {t_start_s: 30.0, t_end_s: 33.0, force_N: [3.0, 4.0, 5.0], torque_Nm: [0.1, 0.15, 0.2], frame: B}
    admittance_mass_kg: 1.0
    admittance_damping_Nspm: 1.0
    admittance_stiffness_Npm: 0.0
    admittance_inertia_kgm2: 1.0
    admittance_damping_Nmsprad: 1.0
    admittance_stiffness_Nmprad: 0.0
    observer_gain_per_s: 5.0
    estimator_period_s: 0.001
ch6_fully_vs_underactuated:
  builder: ch6_fully_vs_underactuated
  description: >-
    Sec 6.4.2 (Fig. 6.7): the hexarotor and a quadrotor with the same mass, inertia, k_f, k_m and arm
    length (chapter-4 ASTC, same position admittance and observer) hover at [0, 0, 1] m and are pushed
    by the same interaction force [3, 4, 5] N (W) during 10-15 s, no torque.
  config:
    duration_s: 20.0
    reference: {start_p_m: [0.0, 0.0, 1.0], goal_p_m: [0.0, 0.0, 1.0], goal_rpy_rad: [0.0, 0.0, 0.0]}
    interactions:
      - {t_start_s: 10.0, t_end_s: 15.0, force_N: [3.0, 4.0, 5.0], frame: W}
    observer_gain_per_s: 5.0
    estimator_period_s: 0.001
