# Foundation check: open-loop hover under the exact feedforward rotor command (issue: foundation).
hover:
  builder: hover
  description: >-
    The table-5.2 hexarotor and the table-2.1 quadrotor each hold a hover at 1 m under u_hover for 10 s.
  config:
    duration_s: 10.0
    hexarotor_preset: thesis_table_5_2
    quadrotor_preset: thesis_table_2_1
    altitude_m: 1.0
