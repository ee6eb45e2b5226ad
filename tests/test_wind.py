"""WindGust (sec 2.5.2/2.5.4): bounds, seeding, window, frames, and the forces the plant receives."""

import numpy as np
import pytest
from pydrake.math import RollPitchYaw
from pydrake.multibody.tree import BodyIndex

from drake_hri.disturbances import WindGust, WindGustConfig

THESIS = dict(min_force_N=[0.0, 0.0, 0.0], max_force_N=[1.5, 1.5, 1.5])


def gust(**kwargs):
    return WindGust(BodyIndex(1), WindGustConfig(**{**THESIS, **kwargs}))


@pytest.mark.parametrize("kwargs, field", [
    (dict(min_force_N=[0.0, 2.0, 0.0], max_force_N=[1.5, 1.5, 1.5]), "min_force_N"),
    (dict(max_force_N=[1.5, 1.5]), "max_force_N"),
    (dict(frame="Q"), "frame"),
    (dict(num_components=0), "num_components"),
    (dict(min_frequency_hz=0.0), "frequencies"),
    (dict(min_frequency_hz=1.0, max_frequency_hz=0.5), "frequencies"),
    (dict(t_start_s=5.0, t_end_s=5.0), "window"),
])
def test_bad_config_raises(kwargs, field):
    with pytest.raises(ValueError, match=field):
        WindGustConfig(**{**THESIS, **kwargs})


def test_every_axis_stays_within_its_bounds_and_uses_the_range():
    g = gust(seed=3, min_force_N=[0.0, 0.2, -1.0], max_force_N=[1.5, 1.0, -0.5])
    t = np.linspace(0.0, 200.0, 40001)
    f = np.array([g.force(tk) for tk in t])
    lo, hi = np.array([0.0, 0.2, -1.0]), np.array([1.5, 1.0, -0.5])
    assert np.all(f >= lo - 1e-12) and np.all(f <= hi + 1e-12)
    # It is a gust, not a constant: each axis sweeps most of its band over 200 s.
    assert np.all(np.ptp(f, axis=0) > 0.5 * (hi - lo))


def test_seeded_and_reproducible():
    t = np.linspace(0.0, 20.0, 201)
    a = np.array([gust(seed=5).force(tk) for tk in t])
    b = np.array([gust(seed=5).force(tk) for tk in t])
    c = np.array([gust(seed=6).force(tk) for tk in t])
    np.testing.assert_array_equal(a, b)
    assert np.abs(a - c).max() > 0.1


def test_zero_outside_its_window():
    g = gust(t_start_s=2.0, t_end_s=4.0)
    np.testing.assert_array_equal(g.force(1.999), 0.0)
    np.testing.assert_array_equal(g.force(4.0), 0.0)
    assert np.any(g.force(3.0) != 0.0)


def test_force_is_the_documented_sum_of_sinusoids():
    """force(t) against WindGustConfig's formula in numpy: lo + (hi - lo) (1 + sum_k c_k sin(2 pi nu_k
    (t - t_start) + phi_k)) / 2, with the weights, frequencies and phases drawn from the seed in the
    documented order (weights normalised per axis, then frequencies, then phases)."""
    config = WindGustConfig(**{**THESIS, "t_start_s": 1.5, "seed": 9, "num_components": 3,
                               "min_force_N": [0.0, -0.5, 0.2], "max_force_N": [1.5, 0.5, 0.4]})
    rng = np.random.default_rng(9)
    c = rng.uniform(0.2, 1.0, size=(3, 3))
    c /= c.sum(axis=1, keepdims=True)
    nu = rng.uniform(config.min_frequency_hz, config.max_frequency_hz, size=(3, 3))
    phi = rng.uniform(0.0, 2 * np.pi, size=(3, 3))
    lo, hi = np.array(config.min_force_N), np.array(config.max_force_N)
    g = WindGust(BodyIndex(1), config)
    for t in (1.5, 2.0, 7.77, 123.4):
        expected = lo + (hi - lo) * (1 + np.sum(c * np.sin(2 * np.pi * nu * (t - 1.5) + phi), axis=1)) / 2
        np.testing.assert_allclose(g.force(t), expected, rtol=1e-13, atol=1e-15)


@pytest.mark.parametrize("frame, seed, t, rpy", [("H", 1, 7.3, [0.1, -0.2, 0.9]),
                                                   ("B", 2, 3.1, [0.25, -0.3, 0.7])])
def test_force_reaches_the_plant_rotated_into_W(frame, seed, t, rpy):
    """An H-frame gust is rotated by the yaw only, a B-frame one by the whole attitude (Drake's RollPitchYaw),
    applied at the body origin with no torque; outside the window the plant gets no force at all."""
    g = gust(seed=seed, frame=frame)
    context = g.CreateDefaultContext()
    context.SetTime(t)
    x = np.zeros(12)
    x[3:6] = rpy
    g.x_input.FixValue(context, x)
    rotation = RollPitchYaw(0, 0, rpy[2]) if frame == "H" else RollPitchYaw(rpy)
    f_W = rotation.ToRotationMatrix().multiply(g.force(t))
    forces = g.spatial_forces_output.Eval(context)
    assert len(forces) == 1 and forces[0].body_index == BodyIndex(1)
    np.testing.assert_allclose(forces[0].F_Bq_W.translational(), f_W, rtol=1e-14)
    np.testing.assert_allclose(forces[0].F_Bq_W.rotational(), 0.0, atol=0)
    np.testing.assert_allclose(forces[0].p_BoBq_B, 0.0, atol=0)
    np.testing.assert_allclose(g.wrench_true_output.Eval(context), np.concatenate([f_W, np.zeros(3)]),
                               rtol=1e-14, atol=1e-15)
    context.SetTime(-1.0)
    assert g.spatial_forces_output.Eval(context) == []
    np.testing.assert_array_equal(g.wrench_true_output.Eval(context), 0.0)


@pytest.mark.parametrize("frame, t_start_s, t_end_s", [("H", 38.5, float("inf")), ("B", 2.5, 6.0), ("W", 2.5, 6.0)])
def test_the_plants_cxx_gust_force_is_the_gusts(frame, t_start_s, t_end_s):
    """The station's C++ gust (``gust_generalized_force``: Drake's Sine, AffineSystem, LinearTransformDensity,
    the held sample's FrameRotations) gives ``[0; R_WF force(t)]`` of the Python WindGust at times across
    its window (0 before t_start and from t_end on), to the rounding of the sines' phases."""
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import ConstantVectorSource
    from drake_hri.disturbances import gust_generalized_force
    from drake_hri.station.loop import _Wiring, _add_gust_force
    config = WindGustConfig(**{**THESIS, "t_start_s": t_start_s, "t_end_s": t_end_s, "frame": frame, "seed": 4,
                               "min_force_N": [0.2, -0.5, 0.0], "max_force_N": [1.5, 0.5, 0.4]})
    rpy = [0.25, -0.3, 0.7]
    x = np.zeros(12)
    x[3:6] = rpy
    builder = DiagramBuilder()
    state = builder.AddSystem(ConstantVectorSource(x))
    port = _add_gust_force(_Wiring(builder, "v"), state.get_output_port(), gust_generalized_force(config), "gust0")
    builder.ExportOutput(port, "force")
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    g = WindGust(BodyIndex(1), config)
    R_WF = {"W": RollPitchYaw(0, 0, 0), "H": RollPitchYaw(0, 0, rpy[2]), "B": RollPitchYaw(rpy)}[frame]
    for t in (0.0, t_start_s - 1e-9, t_start_s, t_start_s + 1e-9, 4.0, 6.0 - 1e-12, 6.0, 7.0, 40.0, 120.0, 1e4):
        context.SetTime(t)
        f_W = R_WF.ToRotationMatrix().multiply(g.force(t))
        np.testing.assert_allclose(diagram.GetOutputPort("force").Eval(context), np.concatenate([np.zeros(3), f_W]),
                                   rtol=1e-12, atol=1e-12, err_msg=f"t = {t}")
