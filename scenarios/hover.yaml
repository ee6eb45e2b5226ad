# Foundation check: open-loop hover under the exact feedforward rotor command.
hover:
  description: >-
    The table-5.2 hexarotor and the table-2.1 quadrotor each hold a hover at 1 m under u_hover for 10 s:
    the drift measures the plant, the allocation and the integrator together.
  thesis: "2.2, 5.3"
  duration_s: 10.0
  log_period_s: 0.01
  vehicles:
    hexarotor:
      vehicle: !Preset {name: thesis_table_5_2}
      reference: !Hover {position_m: [0.0, 0.0, 1.0]}
      controller: !HoverCommand {}
    quadrotor:
      vehicle: !Preset {name: thesis_table_2_1}
      reference: !Hover {position_m: [0.0, 1.5, 1.0]}
      controller: !HoverCommand {}
  analysis: !HoverDrift {}
