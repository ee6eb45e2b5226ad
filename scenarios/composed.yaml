# Experiments the thesis did not run, composed from its parts in YAML alone (no Python): the station wires
# any vehicle with any of the thesis' estimators, interfaces and controllers.
ring_on_hexarotor:
  description: >-
    The chapter-3 sensor ring, wrench split and position admittance on the table-6.1 hexarotor under its
    fully actuated ASTC: a 2 N push on button s1 (at +x_B, normal -x_B) for 3 s moves the vehicle along
    the button's normal while its attitude stays level.
  thesis: ""
  duration_s: 12.0
  log_period_s: 0.01
  log_periods_s: {position_reference: 0.001}
  vehicles:
    hexarotor:
      vehicle: !Preset {name: thesis_table_6_1}
      reference: !Hover {position_m: [0.0, 0.0, 1.0]}
      measurement: !TrueState {}
      observer: {period_s: 0.001, gains_per_s: [5.0, 5.0, 5.0, 5.0, 5.0, 5.0], x_measured_delay_steps: 1}
      ring: {num_sensors: 8, activation_threshold_N: 0.1, radius_m: 0.5}
      splitter: {period_s: 0.001, disturbance_weight: 50.0, force_direction: horizontal}
      interaction_filter: {time_constant_s: 0.35, period_s: 0.001}
      admittance: {mass_kg: 1.5, damping_Nspm: 2.0, stiffness_Npm: 0.0, period_s: 0.001}
      controller: !FullyActuatedAstc {}
      disturbances:
        - !Push {t_start_s: 2.0, t_end_s: 5.0, angle_deg: 0.0, inward_N: 2.0, ramp_s: 0.5}
      disturbance_frame_sample_s: 0.001
  analysis: !PushAnalysis {settle_s: 5.0}

observer_into_astc:
  description: >-
    The sec-4.4.2 run of the table-4.1 quadrotor under the ASTC (sinusoid, 1 m initial z error, force steps
    of 2, 3 and 1 N, the controller's mass and inertia 10 % off) with the chapter-2 momentum observer
    (K_I = 10) fed forward: the ASTC reads p'' from the model (R f_B + F_ext_W)/m - g e_z with the observer's
    estimate instead of an accelerometer.
  thesis: ""
  duration_s: 30.0
  log_period_s: 0.01
  vehicles:
    quadrotor:
      vehicle: !Preset {name: thesis_table_4_1}
      reference: !Sinusoid {amplitude_m: [1.0, 1.0, 0.0], frequency_radps: [1.9, 1.9, 0.0],
                            phase_rad: [0.0, 1.5707963267948966, 0.0], offset_m: [0.0, 0.0, 1.0],
                            yaw_amplitude_rad: 0.3, yaw_frequency_radps: 0.5, ramp_s: 4.0}
      initial_state: {position_offset_m: [0.0, 0.0, 1.0]}
      measurement: !TrueState {}
      observer: {period_s: 0.001, gains_per_s: [10.0, 10.0, 10.0, 10.0, 10.0, 10.0], x_measured_delay_steps: 1}
      controller: !Astc {model_mass_error: 0.1, model_inertia_error: 0.1, acceleration: observer}
      disturbances:
        - !WrenchStep {t_start_s: 8.0, t_end_s: 16.0, force_N: [2.0, 0.0, 0.0]}
        - !WrenchStep {t_start_s: 10.0, t_end_s: 18.0, force_N: [0.0, 3.0, 0.0]}
        - !WrenchStep {t_start_s: 12.0, t_end_s: 20.0, force_N: [0.0, 0.0, 1.0]}
  analysis: !ObserverAnalysis {transient_s: 6.0, steady_after_s: 1.0}
