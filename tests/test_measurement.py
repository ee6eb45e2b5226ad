"""State measurement models: StateMeasurement (zero-order hold, one period of delay) and AdditiveNoise
(no delay), against their defining sampling equations and Gaussian statistics."""

import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput, Sine

from drake_hri.plant import STATE_SIZE
from drake_hri.sensors import AdditiveNoise, MeasurementNoise, StateMeasurement


def _noise_run(std, seed, n=2000, period=1e-3):
    builder = DiagramBuilder()
    u = np.arange(len(std), dtype=float)
    src = builder.AddSystem(ConstantVectorSource(u))
    noise = builder.AddSystem(AdditiveNoise(std, period, seed=seed))
    builder.Connect(src.get_output_port(), noise.u_input)
    log = LogVectorOutput(noise.y_output, builder, period)
    diagram = builder.Build()
    sim = Simulator(diagram)
    sim.AdvanceTo((n - 0.5) * period)
    return log.FindLog(sim.get_context()).data().T - u, noise


def test_additive_noise_statistics_seed_and_feedthrough():
    std = np.array([0.0, 0.5, 2e-3])
    e, noise = _noise_run(std, seed=5)
    assert np.all(e[:, 0] == 0.0)
    # 2000 samples: the sample std is within 3 / sqrt(2 * 2000) = 7 % of the true one (3 sigma).
    np.testing.assert_allclose(np.std(e[:, 1:], axis=0), std[1:], rtol=0.07)
    assert np.all(np.abs(np.mean(e[:, 1:], axis=0)) < 3 * std[1:] / math.sqrt(2000))
    again, _ = _noise_run(std, seed=5)
    np.testing.assert_array_equal(e, again)
    other, _ = _noise_run(std, seed=6)
    assert not np.array_equal(e, other)
    assert noise.HasDirectFeedthrough(0, 0)


@pytest.mark.parametrize("std, period, message", [([-1.0], 1e-3, "std"), ([], 1e-3, "std"),
                                                  ([1.0], 0.0, "period_s")])
def test_additive_noise_rejects_bad_values(std, period, message):
    with pytest.raises(ValueError, match=message):
        AdditiveNoise(std, period)


def test_state_measurement_is_a_zero_order_hold_of_the_samples():
    """Noise-free, the output between samples k T and (k+1) T is the input at k T (no feedthrough)."""
    period = 0.01
    builder = DiagramBuilder()
    omega = 3.0
    sine = builder.AddSystem(Sine(np.ones(STATE_SIZE), omega * np.ones(STATE_SIZE), np.zeros(STATE_SIZE),
                                  STATE_SIZE))
    meas = builder.AddSystem(StateMeasurement(period))
    builder.Connect(sine.get_output_port(0), meas.x_input)
    diagram = builder.Build()
    assert not meas.HasDirectFeedthrough(0, 0)
    sim = Simulator(diagram)
    for t in (0.005, 0.123, 0.4999):
        sim.AdvanceTo(t)
        x = meas.x_measured_output.Eval(meas.GetMyContextFromRoot(sim.get_context()))
        t_sample = math.floor(t / period + 1e-9) * period
        np.testing.assert_allclose(x, math.sin(omega * t_sample), atol=1e-12)


def test_state_measurement_noise_is_gaussian_per_block_and_seeded():
    noise = MeasurementNoise(position_m=0.01, attitude_rad=0.002, velocity_mps=0.05,
                             angular_velocity_radps=0.0, seed=3)
    std = noise.std_vector()

    def run(seed):
        builder = DiagramBuilder()
        src = builder.AddSystem(ConstantVectorSource(np.zeros(STATE_SIZE)))
        meas = builder.AddSystem(StateMeasurement(1e-3, MeasurementNoise(
            position_m=0.01, attitude_rad=0.002, velocity_mps=0.05, angular_velocity_radps=0.0, seed=seed)))
        builder.Connect(src.get_output_port(), meas.x_input)
        log = LogVectorOutput(meas.x_measured_output, builder, 1e-3)
        sim = Simulator(builder.Build())
        sim.AdvanceTo(1.9995)
        return log.FindLog(sim.get_context()).data().T

    e = run(3)
    np.testing.assert_array_equal(e[:, 9:], 0.0)
    np.testing.assert_allclose(np.std(e[:, :9], axis=0), std[:9], rtol=0.07)
    np.testing.assert_array_equal(run(3), e)
    assert not np.array_equal(run(4), e)


def test_measurement_noise_rejects_negative_std_and_period():
    with pytest.raises(ValueError, match="position_m"):
        MeasurementNoise(position_m=-1.0)
    with pytest.raises(ValueError, match="period_s"):
        StateMeasurement(0.0)
