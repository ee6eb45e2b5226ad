# Chapter 4: adaptive super-twisting control (ASTC) of the table-4.1 quadrotor (sec 4.4).
# Builders and metrics: drake_hri/scenarios/ch4.py. Every config key not given takes its default there.
ch4_astc_robustness:
  builder: ch4_astc
  description: >-
    Sec 4.4.2: ASTC on a sinusoid in X and Y (about 20 deg of tilt) from a 1 m initial z error, with force
    steps fx = 2 N, fy = 3 N, fz = 1 N applied and removed at different times, the controller's m and I_B
    10 % off, and Gaussian noise on p, p', p'' and omega_B.
  config:
    duration_s: 30.0
    model_mass_error: 0.1
    model_inertia_error: 0.1
    initial_position_error_m: [0.0, 0.0, 1.0]
    transient_s: 6.0

ch4_astc_vs_stc:
  builder: ch4_astc_vs_stc
  description: >-
    Sec 4.4.3: the ch4_astc_robustness run with the ASTC and with the standard STC (adaptation off,
    alpha = [20, 20, 20, 2]); metrics suffixed _astc and _stc.
  config:
    duration_s: 30.0
    model_mass_error: 0.1
    model_inertia_error: 0.1
    initial_position_error_m: [0.0, 0.0, 1.0]
    transient_s: 6.0
    stc_alpha: [20.0, 20.0, 20.0, 2.0]

ch4_astc_nominal:
  builder: ch4_astc
  description: >-
    The ASTC with an exact model, no noise, no force and no initial error: the feedforward carries the
    sinusoid (position error < 1 mm once the 4 s ramp-in is over).
  config:
    duration_s: 8.0
    model_mass_error: 0.0
    model_inertia_error: 0.0
    initial_position_error_m: [0.0, 0.0, 0.0]
    force_steps: []
    noise: {position_m: 0.0, attitude_rad: 0.0, velocity_mps: 0.0, angular_velocity_radps: 0.0, seed: 0}
    acceleration_noise_mps2: 0.0
    transient_s: 5.0
