# Chapter 3: human-UAV physical interaction through the sensor ring (thesis sec 3.7, 3.8, table 3.1).
ch3_hil:
  builder: ch3_hil
  description: >-
    Sec 3.7 hardware-in-the-loop test (Fig. 3.6): hover; from 8.5 s a constant [2, -2, 0] N in H; buttons
    pressed independently of the force: s3 25-30 s, s4 33-38 s, s5 43-48 s, s4+s5 52-57 s, 0.2 s impacts on
    s3 every 3 s from 60 s to 72 s, s7 78-83 s.
  config:
    duration_s: 86.0
    force_start_s: 8.5
    force_H_N: [2.0, -2.0, 0.0]
ch3_push_hover:
  builder: ch3_push_hover
  description: >-
    Sec 3.8.1 (Fig. 3.8): hover with S = 0 while a person pushes the ring: continuous pushes at s2, s6, s4,
    sudden impacts at s5 and s3, and a two-point push at s4 and s6; buttons from the ring model.
  config:
    duration_s: 73.0
ch3_circle_stiffness:
  builder: ch3_circle_stiffness
  description: >-
    Sec 3.8.2 (Fig. 3.10): a 3 m diameter circle at 0.3 m/s, pushes at s3 (15-17 s) and s1 (30-32 s), run
    for S = 0, 0.1 and 0.5 N/m.
  config:
    duration_s: 75.0
    stiffness_values_Npm: [0.0, 0.1, 0.5]
