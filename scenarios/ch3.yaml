# Chapter 3: human-UAV physical interaction through the sensor ring (thesis sec 3.7, 3.8, table 3.1).
# The loop of Fig. 3.3 on the table-3.1 quadrotor: measurement, observer, ring, split (3.19), low-pass
# (3.20), admittance (3.21) and geometric control (3.22)-(3.27), everything at t_step = 8 ms.
_ch3_loop: &ch3_loop
  vehicle: !Preset {name: thesis_table_3_1}
  reference: !Hover {position_m: [0.0, 0.0, 1.0]}
  measurement: !SampledState {period_s: 0.008}
  observer: {period_s: 0.008, gains_per_s: [5.0, 5.0, 5.0, 5.0, 5.0, 5.0]}
  ring: {num_sensors: 8, activation_threshold_N: 0.1}
  splitter: {period_s: 0.008, disturbance_weight: 50.0, force_direction: horizontal}
  interaction_filter: {time_constant_s: 0.35, period_s: 0.008}
  admittance: {mass_kg: 1.5, damping_Nspm: 1.0, stiffness_Npm: 0.0, period_s: 0.008}
  controller: !Geometric {gains: {period_s: 0.008}}
_ch3_run: &ch3_run
  log_period_s: 0.02
  simulator_config: {integration_scheme: runge_kutta3, max_step_size: 0.008, accuracy: 1.0e-08,
                     use_error_control: true, target_realtime_rate: 0.0, publish_every_time_step: false}

ch3_hil:
  <<: *ch3_run
  description: >-
    Hardware-in-the-loop test (Fig. 3.6): hover; from 8.5 s a constant [2, -2, 0] N in H; buttons pressed
    independently of the force: s3 25-30 s, s4 33-38 s, s5 43-48 s, s4+s5 52-57 s, 0.2 s impacts on s3
    every 3 s from 60 s to 72 s, s7 78-83 s.
  thesis: "3.7"
  duration_s: 86.0
  log_periods_s: {buttons: 0.008, rpy_d: 0.008, position_reference: 0.008, desired_position: 0.008}
  vehicles:
    quadrotor:
      <<: *ch3_loop
      disturbances:
        - !WrenchStep {t_start_s: 8.5, force_N: [2.0, -2.0, 0.0], frame: H}
        - !Press {t_start_s: 25.0, t_end_s: 30.0, sensors: [3]}
        - !Press {t_start_s: 33.0, t_end_s: 38.0, sensors: [4]}
        - !Press {t_start_s: 43.0, t_end_s: 48.0, sensors: [5]}
        - !Press {t_start_s: 52.0, t_end_s: 57.0, sensors: [4, 5]}
        - !Press {t_start_s: 60.0, t_end_s: 60.2, sensors: [3]}
        - !Press {t_start_s: 63.0, t_end_s: 63.2, sensors: [3]}
        - !Press {t_start_s: 66.0, t_end_s: 66.2, sensors: [3]}
        - !Press {t_start_s: 69.0, t_end_s: 69.2, sensors: [3]}
        - !Press {t_start_s: 72.0, t_end_s: 72.2, sensors: [3]}
        - !Press {t_start_s: 78.0, t_end_s: 83.0, sensors: [7]}
  analysis: !HilAnalysis {}

ch3_push_hover:
  <<: *ch3_run
  description: >-
    Hover with S = 0 while a person pushes the ring (Fig. 3.8): continuous pushes at s2, s6, s4, sudden
    impacts at s5 and s3, and a two-point push at s4 and s6, 10 s apart so that each rest position shows
    (D = 1: velocity time constant M/D); buttons from the ring model.
  thesis: "3.8.1"
  duration_s: 73.0
  log_periods_s: {buttons: 0.008, rpy_d: 0.008, position_reference: 0.008, desired_position: 0.008}
  vehicles:
    quadrotor:
      <<: *ch3_loop
      disturbances:
        - !Push {t_start_s: 3.0, t_end_s: 6.0, angle_deg: 45.0, inward_N: 2.0, ramp_s: 0.5}     # s2
        - !Push {t_start_s: 16.0, t_end_s: 19.0, angle_deg: 225.0, inward_N: 2.0, ramp_s: 0.5}  # s6
        - !Push {t_start_s: 29.0, t_end_s: 29.3, angle_deg: 180.0, inward_N: 4.0, ramp_s: 0.1}  # impact at s5
        - !Push {t_start_s: 38.0, t_end_s: 38.3, angle_deg: 90.0, inward_N: 4.0, ramp_s: 0.1}   # impact at s3
        - !Push {t_start_s: 47.0, t_end_s: 50.0, angle_deg: 135.0, inward_N: 2.0, ramp_s: 0.5}  # s4
        - !Push {t_start_s: 60.0, t_end_s: 63.0, angle_deg: 135.0, inward_N: 1.5, ramp_s: 0.5}  # two points: s4 ...
        - !Push {t_start_s: 60.0, t_end_s: 63.0, angle_deg: 225.0, inward_N: 1.5, ramp_s: 0.5}  # ... and s6
  analysis: !PushAnalysis {settle_s: 8.0}

ch3_circle_stiffness:
  <<: *ch3_run
  description: >-
    A 3 m diameter circle at 0.3 m/s (Fig. 3.10), pushes at s3 (15-17 s) and s1 (30-32 s), one vehicle for
    each stiffness S = 0, 0.1 and 0.5 N/m.
  thesis: "3.8.2"
  duration_s: 75.0
  vehicles:
    S0: &circle
      <<: *ch3_loop
      reference: !Circle {center_m: [0.0, 0.0, 1.0], radius_m: 1.5, speed_mps: 0.3, ramp_s: 5.0}
      disturbances:
        - !Push {t_start_s: 15.0, t_end_s: 17.0, angle_deg: 90.0, inward_N: 2.0, ramp_s: 0.4}
        - !Push {t_start_s: 30.0, t_end_s: 32.0, angle_deg: 0.0, inward_N: 2.0, ramp_s: 0.4}
    S0_1:
      <<: *circle
      admittance: {mass_kg: 1.5, damping_Nspm: 1.0, stiffness_Npm: 0.1, period_s: 0.008}
    S0_5:
      <<: *circle
      admittance: {mass_kg: 1.5, damping_Nspm: 1.0, stiffness_Npm: 0.5, period_s: 0.008}
  analysis: !CircleStiffnessAnalysis {settle_after_push_s: 20.0, return_tolerance_m: 0.05}
