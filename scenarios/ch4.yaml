# Chapter 4: adaptive super-twisting control (ASTC) of the table-4.1 quadrotor (sec 4.4).
# The thesis gives no noise levels: those below are a filtered state estimate's (motion capture fused with
# the IMU): 0.2 mm, 0.5 mm/s, gyro 1e-3 rad/s, p'' 2e-3 m/s^2, attitude noise-free. Raised to raw-sensor
# levels, the ASTC's gain rests above the STC's 20 and the chattering claim is lost (docs/deviations.md).
_ch4_loop: &ch4_loop
  vehicle: !Preset {name: thesis_table_4_1}
  reference: !Sinusoid {amplitude_m: [1.0, 1.0, 0.0], frequency_radps: [1.9, 1.9, 0.0],
                        phase_rad: [0.0, 1.5707963267948966, 0.0], offset_m: [0.0, 0.0, 1.0],
                        yaw_amplitude_rad: 0.3, yaw_frequency_radps: 0.5, yaw_offset_rad: 0.0, ramp_s: 4.0}
  initial_state: {position_offset_m: [0.0, 0.0, 1.0]}
  measurement: !NoisyState
    period_s: 0.001
    noise: {position_m: 0.0002, attitude_rad: 0.0, velocity_mps: 0.0005, angular_velocity_radps: 0.001, seed: 4}
    acceleration_std_mps2: 0.002
  controller: !Astc {model_mass_error: 0.1, model_inertia_error: 0.1}
  disturbances: &ch4_force_steps   # sec 4.4.2: f_x = 2 N, f_y = 3 N, f_z = 1 N (W), applied and removed apart
    - !WrenchStep {t_start_s: 8.0, t_end_s: 16.0, force_N: [2.0, 0.0, 0.0]}
    - !WrenchStep {t_start_s: 10.0, t_end_s: 18.0, force_N: [0.0, 3.0, 0.0]}
    - !WrenchStep {t_start_s: 12.0, t_end_s: 20.0, force_N: [0.0, 0.0, 1.0]}
_ch4_run: &ch4_run
  log_period_s: 0.01
  log_periods_s: {wrench_cmd: 0.001, saturation: 0.001}
  fast_logs: [x, position_reference]   # p and p_d at every controller tick: the high-frequency part of e_p
  fast_log_period_s: 0.001

ch4_astc_robustness:
  <<: *ch4_run
  description: >-
    ASTC on a sinusoid in X and Y (about 20 deg of tilt) from a 1 m initial z error, with force steps
    fx = 2 N, fy = 3 N, fz = 1 N applied and removed at different times, the controller's m and I_B 10 %
    off, and Gaussian noise on p, p', p'' and omega_B.
  thesis: "4.4.2"
  duration_s: 30.0
  vehicles:
    quadrotor: *ch4_loop
  analysis: !AstcAnalysis {transient_s: 6.0}

ch4_astc_vs_stc:
  <<: *ch4_run
  description: >-
    The ch4_astc_robustness run with the ASTC and with the standard STC (adaptation off, alpha = [20, 20,
    20, 2]) in one diagram, with the same noise; metrics suffixed _astc and _stc.
  thesis: "4.4.3"
  duration_s: 30.0
  vehicles:
    astc: *ch4_loop
    stc:
      <<: *ch4_loop
      controller: !Stc {model_mass_error: 0.1, model_inertia_error: 0.1, alpha: [20.0, 20.0, 20.0, 2.0]}
  analysis: !AstcAnalysis {transient_s: 6.0}

ch4_astc_nominal:
  <<: *ch4_run
  description: >-
    The ASTC with an exact model, no noise, no force and no initial error: the feedforward carries the
    sinusoid (position error < 1 mm once the 4 s ramp-in is over).
  thesis: "4.4.1"
  duration_s: 8.0
  vehicles:
    quadrotor:
      <<: *ch4_loop
      initial_state: {position_offset_m: [0.0, 0.0, 0.0]}
      measurement: !TrueState {}
      controller: !Astc {model_mass_error: 0.0, model_inertia_error: 0.0}
      disturbances: []
  analysis: !AstcAnalysis {transient_s: 5.0}
