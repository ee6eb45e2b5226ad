"""Campaigns: Monte-Carlo robustness and design sweeps over many scenario runs, on Dask.

A campaign is a YAML file (or the name of one in ``scenarios/campaigns/``)::

    campaign: ch4_astc_vs_stc_montecarlo   # id of the rows (default: the file's stem)
    description: ...
    scenario: ch4_astc_vs_stc              # the base scenario: name, file.yaml or file.yaml:name
    set: {duration_s: 30.0}                # merged over the base scenario for every variant (a list of
                                           # records written here may have entries varied by index)
    seed: 2026                             # campaign seed (draws and variant seeds)
    seed_path: random_seed                 # config field of each variant's random_seed (null: none)
    samples: 200                           # variants per grid point
    timeout_s: 900                         # wall-time limit per run (optional)
    grid:                                  # Cartesian product, values by YAML path
      vehicles.quad.observer.gains_per_s: [[5, 5, 5, 5, 5, 5], [10, 10, 10, 10, 10, 10]]
    random:                                # drawn per sample
      vehicles.quad.measurement.noise.position_m: {normal: [2.0e-4, 2.0e-5]}
      vehicles.quad.vehicle.name: {choice: [a, b]}
      vehicles.quad.reference.position_m.2: {uniform: [0.8, 1.2]}   # an index part: one entry of a list
      model_mass_error:                    # one draw into several fields: a name and its paths
        uniform: [-0.2, 0.2]
        paths: [vehicles.astc.controller.model_mass_error, vehicles.stc.controller.model_mass_error]
    derived:                               # pandas expressions over each row (summary only)
      rms_ratio: rms_position_error_m_astc / rms_position_error_m_stc
    metrics: [rms_ratio, ...]              # what the summary shows (default: every metric)
    group_by: [vehicles.quad.observer.gains_per_s]   # summary groups (default: the grid's)

Each variant is one scenario run on a Dask worker; its row in ``DIR/results.parquet`` holds ``campaign``,
``grid_index``, ``sample``, ``random_seed``, one column per parameter (named by its path or name; lists
and mappings as JSON text), ``status`` (ok / error / timeout), ``error``, ``wall_time_s``, ``worker`` and one
column per metric, named as the metric. ``drake-hri sweep`` (:func:`run_sweep`) runs a campaign and writes
``DIR/summary.html``.
"""

from drake_hri.campaign.command import add_sweep_parser, run_sweep
from drake_hri.campaign.engine import CampaignRun, ResultStore, dask_client, run_campaign, run_variant
from drake_hri.campaign.report import add_derived, statistics, write_summary
from drake_hri.campaign.spec import Campaign, Variant, find_campaign, load_campaign, variants

__all__ = ["Campaign", "CampaignRun", "ResultStore", "Variant", "add_derived", "add_sweep_parser",
           "dask_client", "find_campaign", "load_campaign", "run_campaign", "run_sweep", "run_variant",
           "statistics", "variants", "write_summary"]
