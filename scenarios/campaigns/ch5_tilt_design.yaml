# Thesis sec 5.4.2 as a design sweep: the ch5_tilt_sweep study (TiltDesignStudy: the tilt optimisation of
# drake_hri.design, no simulation) per vehicle and per roll = pitch sinusoid of the Fig. 5.7 family (amplitude x period).
# Per variant: the least-effort configuration-(b) tilts (alpha_h*, beta_h*) for that sinusoid
# (alpha_star_rad_step2 / beta_star_rad_step2: num_steps = 2 makes step 2 the amplitude itself), and
# the table-5.1 ranking of every sign pattern on the sec 5.5.1 reorientation: objective_<pattern> (the
# effort, int ||u|| dt) and alpha_star_rad_<pattern> / beta_star_rad_<pattern>, for the feasible ones.
# Configuration (b) is the pattern a_pm_b_pm.
campaign: ch5_tilt_design
description: >-
  Tilt design over the sign patterns and a family of trajectories: roll = pitch sinusoids of amplitude
  7.5, 15, 22.5 deg and period 2.5, 5, 10 s, for the sec 5.5 vehicle and the table 5.2 prototype; best
  (alpha, beta) per pattern and its effort.
scenario: ch5_tilt_sweep
set:
  analysis: {num_steps: 2, resolution: {grid_size: 5}}
seed: 505
seed_path: null
samples: 1
timeout_s: 1800
grid:
  analysis.base: [sec_5_5, table_5_2]
  analysis.max_amplitude_deg: [7.5, 15.0, 22.5]
  analysis.sinusoid_period_s: [2.5, 5.0, 10.0]
group_by: [analysis.base]
derived:
  alpha_star_deg_sinusoid: alpha_star_rad_step2 * 57.29577951308232
  beta_star_deg_sinusoid: beta_star_rad_step2 * 57.29577951308232
metrics:
  - alpha_star_deg_sinusoid
  - beta_star_deg_sinusoid
  - best_pattern_rank_alternating
  - objective_a_pm_b_pm
  - alpha_star_rad_a_pm_b_pm
  - beta_star_rad_a_pm_b_pm
  - objective_a_pm_b_mp
  - alpha_star_rad_a_pm_b_mp
  - beta_star_rad_a_pm_b_mp
  - objective_a_pm_b_pp
  - alpha_star_rad_a_pm_b_pp
  - beta_star_rad_a_pm_b_pp
  - objective_a_pm_b_mm
  - alpha_star_rad_a_pm_b_mm
  - beta_star_rad_a_pm_b_mm
  - objective_a_mp_b_pm
  - alpha_star_rad_a_mp_b_pm
  - beta_star_rad_a_mp_b_pm
  - objective_a_mp_b_mp
  - alpha_star_rad_a_mp_b_mp
  - beta_star_rad_a_mp_b_mp
  - objective_a_mp_b_pp
  - alpha_star_rad_a_mp_b_pp
  - beta_star_rad_a_mp_b_pp
  - objective_a_mp_b_mm
  - alpha_star_rad_a_mp_b_mm
  - beta_star_rad_a_mp_b_mm
  - objective_a_pp_b_pm
  - alpha_star_rad_a_pp_b_pm
  - beta_star_rad_a_pp_b_pm
  - objective_a_pp_b_mp
  - alpha_star_rad_a_pp_b_mp
  - beta_star_rad_a_pp_b_mp
  - objective_a_pp_b_pp
  - alpha_star_rad_a_pp_b_pp
  - beta_star_rad_a_pp_b_pp
  - objective_a_pp_b_mm
  - alpha_star_rad_a_pp_b_mm
  - beta_star_rad_a_pp_b_mm
  - objective_a_mm_b_pm
  - alpha_star_rad_a_mm_b_pm
  - beta_star_rad_a_mm_b_pm
  - objective_a_mm_b_mp
  - alpha_star_rad_a_mm_b_mp
  - beta_star_rad_a_mm_b_mp
  - objective_a_mm_b_pp
  - alpha_star_rad_a_mm_b_pp
  - beta_star_rad_a_mm_b_pp
  - objective_a_mm_b_mm
  - alpha_star_rad_a_mm_b_mm
  - beta_star_rad_a_mm_b_mm
