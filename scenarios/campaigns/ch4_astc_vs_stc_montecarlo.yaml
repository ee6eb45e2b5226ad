# Thesis sec 4.4.3 over many runs: the ch4_astc_vs_stc scenario (the ASTC and the standard STC flying the
# same run in one diagram with the same noise, metrics suffixed _astc / _stc) over 200 noise seeds
# (random_seed) and a controller model whose mass and inertia are each off by a uniform draw in
# [-20 %, +20 %], the same draw for both controllers (the thesis: one run, +10 % each).
campaign: ch4_astc_vs_stc_montecarlo
description: >-
  ASTC vs STC over 200 noise seeds x model mass error in [-20 %, +20 %] x model inertia error in
  [-20 %, +20 %]: RMS tracking error and chattering index of each, and the fraction of runs where the
  ASTC's RMS error is within 25 % of the STC's while it chatters at least 3x less.
scenario: ch4_astc_vs_stc
seed: 404
samples: 200
timeout_s: 1800
random:
  model_mass_error:
    uniform: [-0.2, 0.2]
    paths: [vehicles.astc.controller.model_mass_error, vehicles.stc.controller.model_mass_error]
  model_inertia_error:
    uniform: [-0.2, 0.2]
    paths: [vehicles.astc.controller.model_inertia_error, vehicles.stc.controller.model_inertia_error]
derived:
  rms_ratio_astc_over_stc: rms_position_error_m_astc / rms_position_error_m_stc
  chattering_ratio_stc_over_astc: chattering_index_stc / chattering_index_astc
  astc_rms_within_25pct_and_3x_less_chattering: >-
    (rms_position_error_m_astc <= 1.25 * rms_position_error_m_stc) &
    (3 * chattering_index_astc <= chattering_index_stc)
metrics:
  - rms_position_error_m_astc
  - rms_position_error_m_stc
  - chattering_index_astc
  - chattering_index_stc
  - max_position_error_m_astc
  - max_position_error_m_stc
  - rms_ratio_astc_over_stc
  - chattering_ratio_stc_over_astc
  - astc_rms_within_25pct_and_3x_less_chattering
