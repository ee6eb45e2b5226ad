"""State measurement models: StateMeasurement (zero-order hold, one period of delay) and AdditiveNoise
(no delay), against their defining sampling equations, Gaussian statistics and Drake's own RandomSource
seeded alike (the compiled GaussianStream draws its samples bit for bit); the seed lives in the Context."""

import math

import numpy as np
import pytest
from pydrake.common import RandomDistribution, RandomGenerator
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput, RandomSource, Sine

from drake_hri.noise_stream import GaussianStream
from drake_hri.plant import STATE_SIZE
from drake_hri.sensors import AdditiveNoise, MeasurementNoise, MeasurementSystems, StateMeasurement


def _noise_run(std, seed, n=2000, period=1e-3):
    builder = DiagramBuilder()
    u = np.arange(len(std), dtype=float)
    src = builder.AddSystem(ConstantVectorSource(u))
    noise = builder.AddSystem(AdditiveNoise(std, period, seed=seed))
    builder.Connect(src.get_output_port(), noise.u_input)
    log = LogVectorOutput(noise.y_output, builder, period)
    diagram = builder.Build()
    sim = Simulator(diagram)
    noise.seed_noise(sim.get_mutable_context())
    sim.AdvanceTo((n - 0.5) * period)
    return log.FindLog(sim.get_context()).data().T - u, noise


def _random_source_samples(size, period, seed, t):
    """Drake's RandomSource seeded with RandomGenerator(seed) (the oracle): its initial output (before its
    draw at t = 0), then its output at each time of ``t``."""
    builder = DiagramBuilder()
    source = builder.AddSystem(RandomSource(RandomDistribution.kGaussian, size, period))
    sim = Simulator(builder.Build())
    source.SetRandomContext(source.GetMyMutableContextFromRoot(sim.get_mutable_context()), RandomGenerator(seed))
    sim.Initialize()
    out = []
    for ti in [None, *t]:
        if ti is not None:
            sim.AdvanceTo(ti)
        out.append(source.get_output_port().Eval(source.GetMyContextFromRoot(sim.get_context())).copy())
    return np.array(out)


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


def test_additive_noise_is_std_times_a_seeded_random_source():
    """y - u is std * w of a RandomSource seeded the same, draw for draw. The log at k T is published before
    the updates of k T (Drake's Simulator makes them at the start of the next step) and shows the draw that a
    controller updating at k T reads: the one the RandomSource shows from its update at k T on."""
    std, period, seed = np.array([0.3, 0.0, 2.0]), 1e-3, 11
    e, _ = _noise_run(std, seed=seed, n=50, period=period)
    w = _random_source_samples(3, period, seed, (np.arange(50) + 0.5) * period)  # mid-interval
    np.testing.assert_allclose(e, std * w[1:], rtol=0, atol=1e-14)  # (u + n) - u: round-off of u ~ 2


@pytest.mark.parametrize("size, seed", [(1, 0), (12, 4), (3, 2**32 - 1)])
def test_gaussian_stream_draws_are_drakes_random_source_bit_for_bit(size, seed):
    """Draw k of the compiled stream equals the RandomSource's value after its k-th update, exactly, over
    more than two chunks of draws, also when an earlier draw is asked for after a later one; the output at
    t is draw floor(t / T) + 1, the new draw from the sample instant k T (Drake's event time) on."""
    period = 1e-3
    k = np.arange(5000)
    w = _random_source_samples(size, period, seed, (k + 0.5) * period)
    stream = GaussianStream(np.ones(size), period, seed)
    context = stream.CreateDefaultContext()
    drawn = np.array([stream.draw(context, ki).copy() for ki in range(len(w))])
    np.testing.assert_array_equal(drawn, w)
    np.testing.assert_array_equal(stream.draw(context, 10), w[10])
    for ki in (0, 1, 7, 999, 1001, 4321):
        for t, expected in ((ki * period, ki + 1), (np.nextafter(ki * period, -1.0), ki)):
            if t < 0:
                continue
            context.SetTime(t)
            np.testing.assert_array_equal(stream.y_output.Eval(context), w[expected], err_msg=f"t = {t!r}")


@pytest.mark.parametrize("std, period, seed, message", [
    ([], 1e-3, 0, "std"), ([1.0, -1.0], 1e-3, 0, "std"), ([float("nan")], 1e-3, 0, "std"),
    ([1.0], 0.0, 0, "period_s"), ([1.0], float("inf"), 0, "period_s"), ([1.0], "1", 0, "period_s"),
    ([1.0], 1e-3, -1, "seed"), ([1.0], 1e-3, 2**32, "seed"), ([1.0], 1e-3, 1.5, "seed")])
def test_gaussian_stream_refuses_bad_values(std, period, seed, message):
    with pytest.raises(ValueError, match=message):
        GaussianStream(std, period, seed)


def test_gaussian_stream_refuses_a_bad_seed_or_draw_index():
    stream = GaussianStream([1.0], 1e-3, 0)
    context = stream.CreateDefaultContext()
    with pytest.raises(ValueError, match="seed"):
        stream.set_seed(context, -3)
    with pytest.raises(ValueError, match="k = -1"):
        stream.draw(context, -1)


def test_gaussian_stream_blocks_draw_what_streams_of_their_own_draw():
    """A stream of two blocks outputs, at every t, block 0's stream beside block 1's, each bit for bit what a
    GaussianStream of its own (std, seed) gives, across chunk boundaries; each block's seed is its own."""
    period = 1e-3
    a = GaussianStream([0.2, 0.0, 3.0], period, 4)
    b = GaussianStream([1.5, 0.5], period, 9)
    both = GaussianStream([0.2, 0.0, 3.0], period, 4, more=[([1.5, 0.5], 9)])
    assert both.blocks == [slice(0, 3), slice(3, 5)] and both.y_output.size() == 5
    ca, cb, cboth = a.CreateDefaultContext(), b.CreateDefaultContext(), both.CreateDefaultContext()

    def at(t):
        for context in (ca, cb, cboth):
            context.SetTime(t)
        return np.concatenate([a.y_output.Eval(ca), b.y_output.Eval(cb)]), both.y_output.Eval(cboth)

    for t in (0.0, 0.0105, 2.047, 2.0485, 5.2, 0.3):  # 2048 draws a chunk; 0.3 s after 5.2 s: a restart
        separate, shared = at(t)
        np.testing.assert_array_equal(shared, separate, err_msg=f"t = {t}")
    np.testing.assert_array_equal(both.draw(cboth, 17, block=1), b.draw(cb, 17))
    both.set_seed(cboth, 123, block=1)
    b.set_seed(cb, 123)
    separate, shared = at(1.0)
    np.testing.assert_array_equal(shared, separate)
    np.testing.assert_array_equal(shared[:3], a.draw(ca, both.draw_index(1.0)))  # block 0 kept its seed


def test_gaussian_stream_refuses_a_bad_block():
    with pytest.raises(ValueError, match=r"std of block 1 = \[\]"):
        GaussianStream([1.0], 1e-3, 0, more=[([], 3)])
    with pytest.raises(ValueError, match="seed of block 1"):
        GaussianStream([1.0], 1e-3, 0, more=[([1.0], -3)])
    stream = GaussianStream([1.0], 1e-3, 0, more=[([1.0], 3)])
    with pytest.raises(ValueError, match="blocks 0..1"):
        stream.set_seed(stream.CreateDefaultContext(), 5, block=2)


def test_the_noise_seed_lives_in_the_context():
    """Two contexts of one diagram seeded differently draw differently; seeded alike, the same stream; the
    default is the constructor's seed, and Drake's SetRandomContext leaves the stream alone."""
    builder = DiagramBuilder()
    src = builder.AddSystem(ConstantVectorSource(np.zeros(2)))
    noise = builder.AddSystem(AdditiveNoise([1.0, 1.0], 1e-3, seed=4))
    builder.Connect(src.get_output_port(), noise.u_input)
    diagram = builder.Build()

    def stream(seed=None, root_generator_seed=None):
        sim = Simulator(diagram)
        if root_generator_seed is not None:
            diagram.SetRandomContext(sim.get_mutable_context(), RandomGenerator(root_generator_seed))
        if seed is not None:
            noise.seed_noise(sim.get_mutable_context(), seed)
        sim.Initialize()
        samples = []
        for k in range(20):
            sim.AdvanceTo((k + 0.5) * 1e-3)
            samples.append(noise.y_output.Eval(noise.GetMyContextFromRoot(sim.get_context())).copy())
        return np.array(samples)

    a = stream()
    np.testing.assert_array_equal(stream(seed=4), a)
    np.testing.assert_array_equal(stream(root_generator_seed=99), a)
    np.testing.assert_array_equal(a, _random_source_samples(2, 1e-3, 4, (np.arange(20) + 0.5) * 1e-3)[1:])
    other = stream(seed=5)
    assert not np.array_equal(other, a)
    np.testing.assert_array_equal(stream(seed=5), other)
    with pytest.raises(ValueError, match="seed"):
        noise.seed_noise(Simulator(diagram).get_mutable_context(), -1)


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


def test_the_initialization_sample_is_latched_by_latch_initial_sample_only():
    """Drake's ZeroOrderHold starts at zero; latch_initial_sample sets it to x(0), which a controller updating
    at t = 0 then reads, and the t = 0 update samples x(0) again."""
    x0 = np.linspace(-1.0, 2.0, STATE_SIZE)
    builder = DiagramBuilder()
    src = builder.AddSystem(ConstantVectorSource(x0))
    meas = builder.AddSystem(StateMeasurement(0.01))
    builder.Connect(src.get_output_port(), meas.x_input)
    sim = Simulator(builder.Build())
    output = lambda: meas.x_measured_output.Eval(meas.GetMyContextFromRoot(sim.get_context()))  # noqa: E731
    sim.Initialize()
    np.testing.assert_array_equal(output(), 0.0)
    meas.latch_initial_sample(sim.get_mutable_context())
    np.testing.assert_array_equal(output(), x0)
    sim.AdvanceTo(0.005)
    np.testing.assert_array_equal(output(), x0)


def test_only_a_held_measurement_latches_an_initialization_sample():
    builder = DiagramBuilder()
    fed_through = MeasurementSystems(builder, "noise", [1.0], 1e-3, 0, hold=False, owner="noise")
    held = MeasurementSystems(builder, "sample", np.zeros(2), 1e-3, 0, hold=True, owner="sample")
    assert (fed_through.holds, held.holds) == (False, True)
    context = builder.Build().CreateDefaultContext()
    with pytest.raises(ValueError, match="noise: a measurement without a hold has no initialization sample"):
        fed_through.latch_initial_sample(context)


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
        meas.seed_noise(sim.get_mutable_context())
        sim.AdvanceTo(1.9995)
        return log.FindLog(sim.get_context()).data().T

    e = run(3)
    np.testing.assert_array_equal(e[:, 9:], 0.0)
    np.testing.assert_allclose(np.std(e[:, :9], axis=0), std[:9], rtol=0.07)
    np.testing.assert_array_equal(run(3), e)
    assert not np.array_equal(run(4), e)


def test_state_measurement_noise_timing_matches_the_zero_order_hold():
    """With noise, x_measured on [k T, (k+1) T) is x(k T) + std * w_k, w_k the draw a RandomSource seeded
    alike makes at k T (its unrestricted update precedes the hold's discrete one), and before the first step
    x(0) + std * w_init: the hold timing is the noise-free one (a controller updating at k T reads the sample
    of (k-1) T, the initialization sample at t = 0)."""
    period, seed, omega = 0.01, 8, 3.0
    noise = MeasurementNoise(position_m=0.1, attitude_rad=0.2, velocity_mps=0.3, angular_velocity_radps=0.4,
                             seed=seed)
    builder = DiagramBuilder()
    sine = builder.AddSystem(Sine(np.ones(STATE_SIZE), omega * np.ones(STATE_SIZE), np.zeros(STATE_SIZE),
                                  STATE_SIZE))
    meas = builder.AddSystem(StateMeasurement(period, noise))
    builder.Connect(sine.get_output_port(0), meas.x_input)
    sim = Simulator(builder.Build())
    meas.seed_noise(sim.get_mutable_context())
    meas.latch_initial_sample(sim.get_mutable_context())
    sim.Initialize()
    x_init = meas.x_measured_output.Eval(meas.GetMyContextFromRoot(sim.get_context())).copy()
    k = np.arange(30)
    w = _random_source_samples(STATE_SIZE, period, seed, (k + 0.5) * period)
    np.testing.assert_array_equal(x_init, noise.std_vector() * w[0])  # sin(0) = 0
    for ki, wi in zip(k, w[1:]):
        sim.AdvanceTo((ki + 0.5) * period)
        x = meas.x_measured_output.Eval(meas.GetMyContextFromRoot(sim.get_context()))
        np.testing.assert_allclose(x, math.sin(omega * ki * period) + noise.std_vector() * wi, rtol=0, atol=1e-15)


def test_measurement_noise_rejects_negative_std_and_period():
    with pytest.raises(ValueError, match="position_m"):
        MeasurementNoise(position_m=-1.0)
    with pytest.raises(ValueError, match="period_s"):
        StateMeasurement(0.0)
    with pytest.raises(ValueError, match="seed"):
        AdditiveNoise([1.0], 1e-3, seed=-1)
    with pytest.raises(ValueError, match="seed"):
        StateMeasurement(1e-3, MeasurementNoise(position_m=1.0, seed=2**32))
