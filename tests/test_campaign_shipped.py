"""The three shipped campaigns on a small size (2-3 variants, shortened runs) on a 2-worker LocalCluster.

Oracles: a row is the direct run of its variant (overrides rebuilt by hand), the physics of each set-up
(the HIL split conserves the observer's estimate, which converges to the wind; no button, no interaction),
the design module called directly, and the thesis' claims (the ASTC chatters less than the STC).
"""

import json

import numpy as np
import pytest
from pydrake.common.yaml import yaml_dump, yaml_load

from drake_hri import design, scenarios
from drake_hri.campaign import add_derived, find_campaign, load_campaign, run_campaign, statistics
from drake_hri.station.config import TiltedHexarotor
from drake_hri.station.parts import physical_params

WAIT_S = 300.0


@pytest.fixture(scope="module")
def client():
    from distributed import Client, LocalCluster
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0",
                      memory_limit=0) as cluster, Client(cluster, timeout=60) as c:
        yield c


def test_ch4_astc_vs_stc_montecarlo(tmp_path, client):
    short = {"duration_s": 4.0, "analysis": {"transient_s": 1.5}}
    run = run_campaign("ch4_astc_vs_stc_montecarlo", tmp_path, client=client, samples=3,
                       set_yaml=json.dumps(short), wait_timeout_s=WAIT_S)
    df = run.results
    assert len(df) == 3 and set(df["status"]) == {"ok"}
    assert df["model_mass_error"].between(-0.2, 0.2).all() and df["model_inertia_error"].between(-0.2, 0.2).all()
    assert df["random_seed"].nunique() == 3
    # Sec 4.4.3: the adaptive gains chatter less than the STC's fixed alpha = [20, 20, 20, 2].
    assert (df["chattering_index_astc"] < df["chattering_index_stc"]).all()
    derived, notes = add_derived(run.campaign, df)
    assert not notes
    fraction = np.mean((df["rms_position_error_m_astc"] <= 1.25 * df["rms_position_error_m_stc"])
                       & (3 * df["chattering_index_astc"] <= df["chattering_index_stc"]))
    stats = statistics(run.campaign, derived).set_index("metric")
    assert stats.loc["astc_rms_within_25pct_and_3x_less_chattering", "mean"] == pytest.approx(fraction)
    row = df.iloc[1]
    errors = {"model_mass_error": row["model_mass_error"], "model_inertia_error": row["model_inertia_error"]}
    overrides = dict(short, random_seed=int(row["random_seed"]),
                     vehicles={"astc": {"controller": errors}, "stc": {"controller": errors}})
    direct = scenarios.run("ch4_astc_vs_stc", overrides_yaml=json.dumps(overrides)).metrics
    for k in ("rms_position_error_m_astc", "rms_position_error_m_stc", "chattering_index_astc",
              "chattering_index_stc"):
        assert row[k] == direct[k], k


def test_ch3_split_montecarlo(tmp_path, client):
    run = run_campaign("ch3_split_montecarlo", tmp_path, client=client, samples=3, wait_timeout_s=WAIT_S)
    df, notes = add_derived(run.campaign, run.results)
    assert len(df) == 3 and set(df["status"]) == {"ok"}
    assert (df["wind_N"] <= 3.0).all()
    assert (df["solver_failures"] == 0).all()
    # No button: the split assigns nothing to the interaction; the observer (K_I = 5/s, 4 s after the
    # wind starts: e^-20 of the step left) has converged to the wind, which is all disturbance.
    assert (df["F_int_error_none_N"] == 0.0).all()
    assert (df["F_dis_error_none_N"] < 1e-3).all()
    d = "vehicles.quadrotor.disturbances."
    for _, row in df.iterrows():
        name = "s" + "s".join(str(s) for s in json.loads(row[d + "1.sensors"]))
        wind = np.array([row[d + "0.force_N.0"], row[d + "0.force_N.1"], 0.0])
        f_int = np.array([row[f"hil_{name}_F_int_{a}_N"] for a in "xyz"])
        f_dis = np.array([row[f"hil_{name}_F_dis_{a}_N"] for a in "xyz"])
        # Buttons pressed without a push: the split still sums to the observed external force (the
        # wind), so the interaction it reports is exactly the disturbance it misses; F_int is horizontal.
        np.testing.assert_allclose(f_int + f_dis, wind, atol=2e-3)
        assert abs(f_int[2]) < 1e-9
        assert row[f"F_int_error_{name}_N"] == pytest.approx(np.linalg.norm(f_int))
        assert row[f"F_dis_error_{name}_N"] == pytest.approx(row[f"F_int_error_{name}_N"], abs=2e-3)


def test_ch5_tilt_design(tmp_path, client):
    spec = yaml_load(filename=str(find_campaign("ch5_tilt_design")))
    spec["grid"] = {"analysis.base": ["sec_5_5"], "analysis.max_amplitude_deg": [15.0, 22.5],
                    "analysis.sinusoid_period_s": [5.0]}
    path = tmp_path / "ch5_tilt_design.yaml"
    path.write_text(yaml_dump(spec))
    fast = {"analysis": {"resolution": {"ranking_samples": 20, "sweep_samples": 11}}}
    run = run_campaign(path, tmp_path / "out", client=client, set_yaml=json.dumps(fast), wait_timeout_s=WAIT_S)
    df, notes = add_derived(run.campaign, run.results)
    assert len(df) == 2 and set(df["status"]) == {"ok"}
    base = physical_params(TiltedHexarotor(base="sec_5_5"))
    t = np.linspace(0.0, 5.0, fast["analysis"]["resolution"]["sweep_samples"])
    for _, row in df.iterrows():
        ref = design.RollPitchSinusoidReference(float(np.radians(row["analysis.max_amplitude_deg"])), 5.0)
        best = design.optimize_tilts(base, design.required_wrenches(base, ref, t),
                                     design.SignPattern.configuration_b())
        assert row["alpha_star_rad_step2"] == pytest.approx(best.alpha_rad, abs=1e-6)
        assert row["beta_star_rad_step2"] == pytest.approx(best.beta_rad, abs=1e-6)
        assert row["alpha_star_deg_sinusoid"] == pytest.approx(np.degrees(best.alpha_rad), abs=1e-4)
        # Table 5.1: configuration (b) within 1 % of the least-effort pattern on the sec 5.5.1 trajectory.
        assert row["best_pattern_alternating"] == 1.0
        assert row["objective_a_pm_b_pm"] <= 1.01 * min(row[c] for c in df.columns
                                                      if c.startswith("objective_") and np.isfinite(row[c]))
    assert load_campaign(path).group_by == ("analysis.base",)
