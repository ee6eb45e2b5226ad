# Chapter 6: human-UAV physical interaction with the fully actuated hexarotor (thesis sec 6.4, table 6.1).
# The controllers read the true state; the observer has its own noise-free sample (T_e = 1 ms, one sample of
# delay); admittance M = D = 1, S = 0 for force and torque (6.15), (6.16); observer K = 5 (6.11).
_ch6_hexarotor: &ch6_hexarotor
  # Table 6.1 prints no rotor bound; the thesis' simulations evidently fly without one (docs/deviations.md):
  # u in [-10 u_max, 10 u_max], the analyses report the commands against the real [0, u_max].
  vehicle: !Preset {name: thesis_table_6_1, lift_rotor_bounds: true}
  # Sec 6.4.1: hover at z = 1 m, then at t = 2 s a new hover pose [4, 3, 1] m, [0.1, 0.2, 0.3] rad (the
  # thesis gives no limits for the move; these finish it before the first interaction at 10 s).
  reference: !Waypoints
    points_m: [[0.0, 0.0, 1.0], [4.0, 3.0, 1.0]]
    rpys_rad: [[0.0, 0.0, 0.0], [0.1, 0.2, 0.3]]
    v_max_mps: 2.0
    a_max_mps2: 1.0
    rate_max_radps: 0.3
    accel_max_radps2: 0.3
    start_s: 2.0
  measurement: !TrueState {}
  observer: {period_s: 0.001, gains_per_s: [5.0, 5.0, 5.0, 5.0, 5.0, 5.0], x_measured_delay_steps: 1}
  admittance: {mass_kg: 1.0, damping_Nspm: 1.0, stiffness_Npm: 0.0, period_s: 0.001}
  orientation_admittance: {inertia_kgm2: 1.0, damping_Nmsprad: 1.0, stiffness_Nmprad: 0.0, period_s: 0.001}
  controller: !FullyActuatedAstc {}
  # Force [3, 4, 5] N (B) during 10-15 s, torque [0.1, 0.15, 0.2] N m (B) during 20-23 s, both during 30-33 s.
  disturbances:
    - !WrenchStep {t_start_s: 10.0, t_end_s: 15.0, force_N: [3.0, 4.0, 5.0], frame: B}
    - !WrenchStep {t_start_s: 20.0, t_end_s: 23.0, torque_Nm: [0.1, 0.15, 0.2], frame: B}
    - !WrenchStep {t_start_s: 30.0, t_end_s: 33.0, force_N: [3.0, 4.0, 5.0], torque_Nm: [0.1, 0.15, 0.2],
                   frame: B}
  disturbance_frame_sample_s: 0.001
# Sec 6.4.2: hover at [0, 0, 1] m, one push [3, 4, 5] N (W) during 10-15 s, no torque.
_ch6_hover: &ch6_hover !Hover {position_m: [0.0, 0.0, 1.0]}
_ch6_push: &ch6_push
  - !WrenchStep {t_start_s: 10.0, t_end_s: 15.0, force_N: [3.0, 4.0, 5.0], frame: W}
_ch6_hover_hexarotor: &ch6_hover_hexarotor
  <<: *ch6_hexarotor
  reference: *ch6_hover
  disturbances: *ch6_push
# The quadrotor with the hexarotor's mass, inertia, k_f, k_m and table 6.1's arm length l = 0.4 m, under the
# chapter-4 ASTC (its position surface shares lambda_1 = 15 with the hexarotor's), with the same position
# admittance and observer; it has no orientation admittance (its attitude follows its thrust).
_ch6_quadrotor: &ch6_quadrotor
  <<: *ch6_hover_hexarotor
  vehicle: !SameDynamicsQuadrotor {like: thesis_table_6_1, arm_length_m: 0.4, lift_rotor_bounds: true}
  orientation_admittance: null
  controller: !Astc {}
_ch6_run: &ch6_run
  log_period_s: 0.01
  fast_logs: [wrench_cmd, alpha]   # the chattering index and the STC's gains read every controller sample
  fast_log_period_s: 0.001
# Beyond the thesis: the rotor bounds of the params enforced (u in [0, u_max]), the admittances limited to the
# wrench set with a quarter of the rotor range kept for the feedback, the hexarotor's roll and pitch reference
# where hover is feasible with a 10 % margin, and the torque-priority allocation.
_ch6_bounds: &ch6_bounds
  vehicle: !Preset {name: thesis_table_6_1, lift_rotor_bounds: false}
  admittance_limit: !RotorBoxLimit {margin: 0.25}
  orientation_tilt_limit: {hover_margin: 0.1, brake_accel_radps2: 1.0}
  allocation: torque_priority

ch6_hri_fully_actuated:
  <<: *ch6_run
  description: >-
    Sec 6.4.1 (Figs. 6.5, 6.6): table-6.1 hexarotor under the fully actuated ASTC, hovering at z = 1 m;
    at t = 2 s a new hover pose p = [4, 3, 1] m, Theta = [0.1, 0.2, 0.3] rad; interaction force
    [3, 4, 5] N (B) during 10-15 s, torque [0.1, 0.15, 0.2] N m (B) during 20-23 s, both during 30-33 s;
    admittance M = D = 1, S = 0 for force and torque; observer K = 5; T_e = 1 ms.
  thesis: "6.4.1"
  duration_s: 40.0
  vehicles:
    hexarotor: *ch6_hexarotor
  analysis: !InteractionAnalysis {}

ch6_fully_vs_underactuated:
  <<: *ch6_run
  description: >-
    Sec 6.4.2 (Fig. 6.7): the hexarotor and a quadrotor with the same mass, inertia, k_f, k_m and arm
    length (chapter-4 ASTC, same position admittance and observer) hover at [0, 0, 1] m and are pushed
    by the same interaction force [3, 4, 5] N (W) during 10-15 s, no torque.
  thesis: "6.4.2"
  duration_s: 20.0
  vehicles:
    hexarotor: *ch6_hover_hexarotor
    quadrotor: *ch6_quadrotor
  analysis: !ComparisonAnalysis {after_s: 5.0}

ch6_astc_vs_stc:
  <<: *ch6_run
  description: >-
    The ch6_hri_fully_actuated run twice: with the fully actuated ASTC, and with the same controller with
    adaptation off and its super-twisting gains fixed to the ASTC's peak alpha of that run (per channel);
    metrics suffixed _astc and _stc.
  thesis: "6.4.1"
  duration_s: 40.0
  vehicles:
    hexarotor: *ch6_hexarotor
  analysis: !AstcVsStcAnalysis {}

ch6_hri_fully_actuated_bounded:
  <<: *ch6_run
  description: >-
    The ch6_hri_fully_actuated timeline with the hexarotor's rotor bounds enforced (u in [0, u_max]), the
    wrench-set limited admittances and the torque-priority allocation: the reference renders the
    admittance as far as the rotors can with a quarter of their range kept for the feedback, and yields
    like the free vehicle beyond; its roll and pitch stay where hover is feasible with a 10 % margin.
  thesis: ""
  duration_s: 40.0
  vehicles:
    hexarotor:
      <<: [*ch6_bounds, *ch6_hexarotor]
  analysis: !InteractionAnalysis {}

ch6_hri_fully_actuated_bounded_unlimited:
  <<: *ch6_run
  description: >-
    Negative control of ch6_hri_fully_actuated_bounded: the rotor bounds enforced, the thesis' admittances
    (no limit), the same torque-priority allocation. The admittance asks for more than the rotors make; the
    vehicle saturates and loses the reference.
  thesis: ""
  duration_s: 40.0
  vehicles:
    hexarotor:
      <<: *ch6_hexarotor
      vehicle: !Preset {name: thesis_table_6_1, lift_rotor_bounds: false}
      allocation: torque_priority
  analysis: !InteractionAnalysis {}

ch6_fully_vs_underactuated_bounded:
  <<: *ch6_run
  description: >-
    The ch6_fully_vs_underactuated timeline with both vehicles' rotor bounds enforced and the wrench-set
    limited admittances (hexarotor: rotor box, torque-priority allocation; quadrotor: thrust range and a
    0.5 rad tilt bound; both with a quarter of the rotor range kept for the feedback).
  thesis: ""
  duration_s: 20.0
  vehicles:
    hexarotor:
      <<: [*ch6_bounds, *ch6_hover_hexarotor]
    quadrotor:
      <<: *ch6_quadrotor
      vehicle: !SameDynamicsQuadrotor {like: thesis_table_6_1, arm_length_m: 0.4, lift_rotor_bounds: false}
      admittance_limit: !ThrustTiltLimit {margin: 0.25, max_tilt_rad: 0.5}
  analysis: !ComparisonAnalysis {after_s: 5.0}
