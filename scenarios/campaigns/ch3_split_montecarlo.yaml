# Thesis sec 3.7 (the HIL set-up of ch3_hil) over many runs: a constant wind in a random horizontal
# direction, and 1, 2 or 3 ring buttons held pressed by hand (no force of their own) while it blows.
# Truth in this set-up: F_int = 0 (the buttons are pressed without pushing), F_dis = the wind. The
# separation errors are taken in the no-button window (the half window before the press) and in the
# button window (its last half), from the ch3_hil metrics hil_<window>_F_int_<axis>_N / _F_dis_.
campaign: ch3_split_montecarlo
description: >-
  ch3_hil over 200 random winds (x, y each uniform in [-2.1, 2.1] N in H, |F| <= 3 N) and a random
  button set (s3; s4+s5; s6+s7+s8) pressed during 10-16 s: separation errors |F_int_hat - F_int_true|
  and |F_dis_hat - F_dis_true| without and with the buttons.
scenario: ch3_hil
set:
  duration_s: 16.5
  vehicles:
    quadrotor:
      disturbances:
        - !WrenchStep {t_start_s: 2.0, force_N: [2.0, -2.0, 0.0], frame: H}
        - !Press {t_start_s: 10.0, t_end_s: 16.0, sensors: [3]}
seed: 303
samples: 200
timeout_s: 1800
random:
  vehicles.quadrotor.disturbances.0.force_N.0: {uniform: [-2.1, 2.1]}
  vehicles.quadrotor.disturbances.0.force_N.1: {uniform: [-2.1, 2.1]}
  vehicles.quadrotor.disturbances.1.sensors: {choice: [[3], [4, 5], [6, 7, 8]]}
group_by: [vehicles.quadrotor.disturbances.1.sensors]
derived:
  wind_N: >-
    sqrt(`vehicles.quadrotor.disturbances.0.force_N.0` ** 2
    + `vehicles.quadrotor.disturbances.0.force_N.1` ** 2)
  F_int_error_none_N: sqrt(hil_none_F_int_x_N ** 2 + hil_none_F_int_y_N ** 2 + hil_none_F_int_z_N ** 2)
  F_dis_error_none_N: >-
    sqrt((hil_none_F_dis_x_N - `vehicles.quadrotor.disturbances.0.force_N.0`) ** 2 + (hil_none_F_dis_y_N - `vehicles.quadrotor.disturbances.0.force_N.1`) ** 2
    + hil_none_F_dis_z_N ** 2)
  F_int_error_s3_N: sqrt(hil_s3_F_int_x_N ** 2 + hil_s3_F_int_y_N ** 2 + hil_s3_F_int_z_N ** 2)
  F_dis_error_s3_N: >-
    sqrt((hil_s3_F_dis_x_N - `vehicles.quadrotor.disturbances.0.force_N.0`) ** 2 + (hil_s3_F_dis_y_N - `vehicles.quadrotor.disturbances.0.force_N.1`) ** 2
    + hil_s3_F_dis_z_N ** 2)
  F_int_error_s4s5_N: sqrt(hil_s4s5_F_int_x_N ** 2 + hil_s4s5_F_int_y_N ** 2 + hil_s4s5_F_int_z_N ** 2)
  F_dis_error_s4s5_N: >-
    sqrt((hil_s4s5_F_dis_x_N - `vehicles.quadrotor.disturbances.0.force_N.0`) ** 2 + (hil_s4s5_F_dis_y_N - `vehicles.quadrotor.disturbances.0.force_N.1`) ** 2
    + hil_s4s5_F_dis_z_N ** 2)
  F_int_error_s6s7s8_N: sqrt(hil_s6s7s8_F_int_x_N ** 2 + hil_s6s7s8_F_int_y_N ** 2 + hil_s6s7s8_F_int_z_N ** 2)
  F_dis_error_s6s7s8_N: >-
    sqrt((hil_s6s7s8_F_dis_x_N - `vehicles.quadrotor.disturbances.0.force_N.0`) ** 2 + (hil_s6s7s8_F_dis_y_N - `vehicles.quadrotor.disturbances.0.force_N.1`) ** 2
    + hil_s6s7s8_F_dis_z_N ** 2)
metrics:
  - wind_N
  - F_int_error_none_N
  - F_dis_error_none_N
  - F_int_error_s3_N
  - F_dis_error_s3_N
  - F_int_error_s4s5_N
  - F_dis_error_s4s5_N
  - F_int_error_s6s7s8_N
  - F_dis_error_s6s7s8_N
  - solver_failures
