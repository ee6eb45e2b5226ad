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
ch6_astc_vs_stc:
  builder: ch6_astc_vs_stc
  description: >-
    The ch6_hri_fully_actuated run twice: with the fully actuated ASTC, and with the same controller with
    adaptation off and its super-twisting gains fixed to the ASTC's peak alpha of that run (per channel);
    metrics suffixed _astc and _stc.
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
# Beyond the thesis: the same timelines with the rotor bounds of the params enforced (u in [0, u_max]).
ch6_hri_fully_actuated_bounded:
  builder: ch6_hri
  description: >-
    The ch6_hri_fully_actuated timeline with the hexarotor's rotor bounds enforced (u in [0, u_max]), the
    wrench-set limited admittances and the torque-priority allocation: the reference renders the
    admittance as far as the rotors can with a quarter of their range kept for the feedback, and yields
    like the free vehicle beyond; its roll and pitch stay where hover is feasible with a 10 % margin.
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
    lift_rotor_bounds: false
    wrench_limit: true
    wrench_limit_margin: 0.25
    tilt_limit_margin: 0.1
    allocation: torque_priority
ch6_hri_fully_actuated_bounded_unlimited:
  builder: ch6_hri
  description: >-
    Negative control of ch6_hri_fully_actuated_bounded: the rotor bounds enforced, the thesis' admittances
    (no limit), the same torque-priority allocation. The admittance asks for more than the rotors make; the
    vehicle saturates and loses the reference.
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
    lift_rotor_bounds: false
    wrench_limit: false
    allocation: torque_priority
ch6_fully_vs_underactuated_bounded:
  builder: ch6_fully_vs_underactuated
  description: >-
    The ch6_fully_vs_underactuated timeline with both vehicles' rotor bounds enforced and the wrench-set
    limited admittances (hexarotor: rotor box, torque-priority allocation; quadrotor: thrust range and a
    0.5 rad tilt bound; both with a quarter of the rotor range kept for the feedback).
  config:
    duration_s: 20.0
    reference: {start_p_m: [0.0, 0.0, 1.0], goal_p_m: [0.0, 0.0, 1.0], goal_rpy_rad: [0.0, 0.0, 0.0]}
    interactions:
      - {t_start_s: 10.0, t_end_s: 15.0, force_N: [3.0, 4.0, 5.0], frame: W}
    observer_gain_per_s: 5.0
    estimator_period_s: 0.001
    lift_rotor_bounds: false
    wrench_limit: true
    wrench_limit_margin: 0.25
    tilt_limit_margin: 0.1
    allocation: torque_priority
