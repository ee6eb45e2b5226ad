"""MomentumObserver (thesis 2.17-2.22): closed-form updates, step responses, exactness, saturation, errors.

Oracles: the exact sampled solution of (2.19), Newton-Euler with Drake's MultibodyPlant as the ground
truth (ExternalWrenchSchedule.wrench_true), the closed-form poles of the two discretisations, and the
T^2 scaling of the trapezoid quadrature.
"""

import math

import numpy as np
import pytest
from pydrake.math import RollPitchYaw
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput

from drake_hri.control.allocation import RotorAllocation
from drake_hri.disturbances import ExternalWrenchSchedule, WrenchStep
from drake_hri.geometry import allocation_matrix
from drake_hri.observers import MomentumObserver, MomentumObserverParams
from drake_hri.params import MultirotorParams
from drake_hri.plant import AddMultirotor
from drake_hri.station.scenario import default_simulator_config
from drake_hri.sensors import StateMeasurement

QUAD = MultirotorParams.thesis_table_2_1()
QUAD_J = allocation_matrix(QUAD)
HOVER = np.array([0.0, 0.0, 1.0, 0, 0, 0, 0, 0, 0, 0, 0, 0])


def run_open_loop(*, wrench_cmd, steps=(), x0=HOVER, observer=None, duration_s=1.5, params=QUAD,
                  feed_request=False):
    """Plant under a constant wrench command, measured at the observer period (noise-free).

    Returns (t, estimate [F_ext_W, tau_ext_B] (N x 6), truth [f_W, tau_B] (N x 6), F_ext_H (N x 3),
    x (N x 12)); the logs sample every observer period, just after each update.
    """
    observer = observer or MomentumObserverParams()
    b = DiagramBuilder()
    m = AddMultirotor(b, params)
    alloc = b.AddSystem(RotorAllocation(params))
    src = b.AddSystem(ConstantVectorSource(np.asarray(wrench_cmd, float)))
    b.Connect(src.get_output_port(), alloc.wrench_cmd_input)
    b.Connect(alloc.rotor_command_output, m.rotor_command_input)
    sched = b.AddSystem(ExternalWrenchSchedule(m.body.index(), list(steps)))
    b.Connect(m.state_output, sched.x_input)
    b.Connect(sched.spatial_forces_output, m.external_force_inputs[0])
    meas = b.AddSystem(StateMeasurement(observer.period_s))
    b.Connect(m.state_output, meas.x_input)
    obs = b.AddSystem(MomentumObserver(params, observer))
    b.Connect(meas.x_measured_output, obs.x_measured_input)
    if feed_request:
        requested = b.AddSystem(ConstantVectorSource(np.concatenate([[0, 0], wrench_cmd])))
        b.Connect(requested.get_output_port(), obs.produced_wrench_input)
    else:
        b.Connect(alloc.produced_wrench_output, obs.produced_wrench_input)
    T = observer.period_s
    logs = [LogVectorOutput(port, b, T) for port in
            (obs.F_ext_W_output, obs.tau_ext_B_output, sched.wrench_true_output, obs.wrench_ext_H_output,
             m.state_output)]
    diagram = b.Build()
    sim = Simulator(diagram)
    ApplySimulatorConfig(default_simulator_config(accuracy=1e-10), sim)
    m.set_thesis_state(sim.get_mutable_context(), x0)
    meas.latch_initial_sample(sim.get_mutable_context())
    sim.Initialize()
    sim.AdvanceTo(duration_s)
    data = [log.FindLog(sim.get_context()) for log in logs]
    t = data[0].sample_times()
    est = np.hstack([data[0].data().T, data[1].data().T])
    return t, est, data[2].data().T, data[3].data().T[:, :3], data[4].data().T


def hover_cmd(thrust=QUAD.weight_N, torque=(0.0, 0.0, 0.0)):
    return np.concatenate([[thrust], torque])


# --------------------------------------------------------------------------------------------------
# Parameters
# --------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("kwargs, field", [
    (dict(gains_per_s=[10, 10, 0, 10, 10, 10]), "gains_per_s"),
    (dict(gains_per_s=[10, -1, 10, 10, 10, 10]), "gains_per_s"),
    (dict(gains_per_s=[10] * 5), "gains_per_s"),
    (dict(gains_per_s=[10, 10, float("nan"), 10, 10, 10]), "gains_per_s"),
    (dict(period_s=0.0), "period_s"),
    (dict(period_s=-0.01), "period_s"),
    (dict(discretization="tustin"), "discretization"),
    (dict(x_measured_delay_steps=2), "x_measured_delay_steps"),
    (dict(discretization="forward_euler", gains_per_s=[100.0] * 6, period_s=0.02), "K_I T = 2"),
    (dict(discretization="exponential", gains_per_s=[400.0] * 6, period_s=0.008), "K_I T = 3.2"),
])
def test_bad_params_raise_naming_the_field(kwargs, field):
    with pytest.raises(ValueError, match=field.replace("(", r"\(")):
        MomentumObserverParams(**kwargs)


def test_stability_limits_are_the_closed_form_ones():
    # Forward Euler: pole 1 - K T, stable up to K T < 2 (just below is accepted).
    MomentumObserverParams(discretization="forward_euler", gains_per_s=[249.0] * 6, period_s=0.008)
    # Exponential: stable for every K T; accepted up to the Nyquist bound K T < pi.
    p = MomentumObserverParams(gains_per_s=[390.0] * 6, period_s=0.008)
    assert np.all((p.pole > 0) & (p.pole < 1))


def test_sampled_time_constants():
    exact = MomentumObserverParams(gains_per_s=[10.0] * 6, period_s=0.008)
    np.testing.assert_allclose(exact.sampled_time_constant_s, 0.1, rtol=1e-12)
    euler = MomentumObserverParams(gains_per_s=[10.0] * 6, period_s=0.008, discretization="forward_euler")
    # -T / ln(1 - K T) = 0.008 / 0.08338 = 0.09594 s: 4.1 % short of 1 / K (the "4 % off").
    np.testing.assert_allclose(euler.sampled_time_constant_s, 0.008 / -math.log(0.92), rtol=1e-12)
    assert 0.035 < 1 - euler.sampled_time_constant_s[0] / 0.1 < 0.045


# --------------------------------------------------------------------------------------------------
# The system on its own, with fixed inputs: the update against its hand derivation
# --------------------------------------------------------------------------------------------------
def test_ports_and_no_direct_feedthrough():
    obs = MomentumObserver(QUAD)
    assert [obs.get_input_port(i).get_name() for i in range(obs.num_input_ports())] == [
        "x_measured", "produced_wrench_B"]
    assert [(obs.get_output_port(i).get_name(), obs.get_output_port(i).size())
            for i in range(obs.num_output_ports())] == [
        ("wrench_ext_H", 6), ("wrench_ext_B", 6), ("F_ext_W", 3), ("tau_ext_B", 3), ("published_state", 15)]
    for i in range(obs.num_input_ports()):
        for o in range(obs.num_output_ports()):
            assert not obs.HasDirectFeedthrough(i, o)


def _fixed_input_run(x, wrench, n_updates, observer=None, params=QUAD):
    obs = MomentumObserver(params, observer or MomentumObserverParams())
    sim = Simulator(obs)
    ctx = sim.get_mutable_context()
    obs.x_measured_input.FixValue(ctx, x)
    obs.produced_wrench_input.FixValue(ctx, wrench)
    T = obs.observer_params.period_s
    sim.AdvanceTo((n_updates - 0.5) * T)  # updates at 0, T, ..., (n-1) T
    return obs, ctx


@pytest.mark.parametrize("discretization", ["exponential", "forward_euler"])
def test_update_matches_the_sampled_solution_of_2_19(discretization):
    # A vehicle held at rest (Q constant) at roll 0.2, pitch -0.1, yaw 0.7, with rotors producing f_B and
    # tau_B: the external wrench that balances them is Lambda_ext = -[R f_B - m g e3; tau_B], and the
    # residual after n updates (two fill the memory) is Lambda_ext (1 - a^(n - 2)).
    op = MomentumObserverParams(discretization=discretization)
    x = np.zeros(12)
    x[3:6] = [0.2, -0.1, 0.7]
    wrench = np.array([0.0, 0.0, 9.0, 0.02, -0.01, 0.005])
    R = RollPitchYaw(x[3:6]).ToRotationMatrix()
    F_W = -(R.multiply(wrench[:3]) - [0, 0, QUAD.weight_N])
    n = 12
    obs, ctx = _fixed_input_run(x, wrench, n, op)
    a = op.pole[0]
    gain = 1 - a ** (n - 2)
    np.testing.assert_allclose(obs.F_ext_W_output.Eval(ctx), gain * F_W, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(obs.tau_ext_B_output.Eval(ctx), -gain * wrench[3:], rtol=1e-12)
    F_H = RollPitchYaw(0, 0, 0.7).ToRotationMatrix().inverse().multiply(gain * F_W)
    np.testing.assert_allclose(obs.wrench_ext_H_output.Eval(ctx)[:3], F_H, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(obs.wrench_ext_B_output.Eval(ctx)[:3], R.inverse().multiply(gain * F_W),
                               rtol=1e-12, atol=1e-14)


def test_gyroscopic_term_is_not_an_external_torque():
    # Spinning at constant omega about a non-principal axis needs tau = omega x I omega (Euler): with the
    # rotors producing exactly that and the momentum constant, the residual torque is zero.
    params = MultirotorParams.thesis_table_4_1()
    w = np.array([0.3, -0.4, 1.2])
    x = np.zeros(12)
    x[9:12] = w
    tau = np.cross(w, params.inertia_matrix @ w)
    obs, ctx = _fixed_input_run(x, np.concatenate([[0, 0, params.weight_N], tau]), 8, params=params)
    np.testing.assert_allclose(obs.tau_ext_B_output.Eval(ctx), 0.0, atol=1e-15)


def test_nan_measurement_raises():
    x = HOVER.copy()
    x[7] = np.nan
    with pytest.raises(ValueError, match="x_measured"):
        _fixed_input_run(x, np.array([0, 0, 9.81, 0, 0, 0]), 3)


def test_nan_rotor_wrench_raises():
    with pytest.raises(ValueError, match="produced_wrench_B"):
        _fixed_input_run(HOVER.copy(), np.array([0, 0, np.nan, 0, 0, 0]), 3)


def test_observer_revalidates_params_changed_after_construction():
    """The dataclass is mutable: K_I T beyond the exponential update's Nyquist bound (pi) set after the
    params were built is refused when the observer is built, naming the fields."""
    observer = MomentumObserverParams(gains_per_s=[10.0] * 6, period_s=0.008)
    observer.gains_per_s = [10.0, 10.0, 10.0, 10.0, 10.0, 500.0]  # K_I T = 4 on tau_z
    with pytest.raises(ValueError, match=r"K_I T = 4 \(gains_per_s = .*period_s = 0.008\) must be < 3.142"):
        MomentumObserver(MultirotorParams.thesis_table_3_1(), observer)


# --------------------------------------------------------------------------------------------------
# Closed loop with the plant: exactness
# --------------------------------------------------------------------------------------------------
F_STEP_W = np.array([1.38, 1.38, -0.42])
TAU_STEP_B = np.array([0.004, -0.003, 0.005])
T_STEP = 0.3


def _fit_time_constant(t, est, truth, t0, t1):
    """-1 / slope of log|truth - estimate| on [t0, t1] (the sampled first-order response)."""
    k = (t > t0) & (t < t1)
    return -1.0 / np.polyfit(t[k], np.log(np.abs(truth - est[k])), 1)[0]


@pytest.fixture(scope="module")
def hover_step():
    steps = [WrenchStep(T_STEP, np.inf, F_STEP_W, [0, 0, 0], "W"),
             WrenchStep(T_STEP, np.inf, [0, 0, 0], TAU_STEP_B, "B")]
    return run_open_loop(wrench_cmd=hover_cmd(), steps=steps)


def test_no_wrench_residual_in_hover_is_below_1e_6(hover_step):
    t, est, *_ = hover_step
    assert np.abs(est[t < T_STEP]).max() < 1e-6


def test_step_time_constant_is_one_over_K_I(hover_step):
    t, est, truth, *_ = hover_step
    for i in range(6):
        tau = _fit_time_constant(t, est[:, i], truth[-1, i], T_STEP + 0.03, T_STEP + 0.5)
        assert abs(tau - 0.1) < 0.02 * 0.1, (i, tau)


def test_steady_estimate_in_hover_is_within_1e_3(hover_step):
    t, est, truth, *_ = hover_step
    k = t > T_STEP + 1.0  # ten time constants
    np.testing.assert_allclose(truth[k, 3:], np.tile(TAU_STEP_B, (k.sum(), 1)), atol=1e-12)
    assert np.abs(est[k, :3] - F_STEP_W).max() < 1e-3 * np.linalg.norm(F_STEP_W)
    assert np.abs(est[k, 3:] - TAU_STEP_B).max() < 1e-3 * np.linalg.norm(TAU_STEP_B)


def test_forward_euler_time_constant_is_4_percent_short():
    # The same step with the Euler update of (2.18): the fit must fail the 2 % check (negative control).
    op = MomentumObserverParams(discretization="forward_euler")
    t, est, truth, *_ = run_open_loop(wrench_cmd=hover_cmd(), observer=op, duration_s=0.9,
                                      steps=[WrenchStep(T_STEP, np.inf, F_STEP_W, [0, 0, 0], "W")])
    tau = _fit_time_constant(t, est[:, 0], F_STEP_W[0], T_STEP + 0.03, T_STEP + 0.5)
    assert 0.035 < 1 - tau / 0.1 < 0.05


def test_steady_estimate_while_yawing_at_constant_rate():
    # Yaw rate 1 rad/s; an external yaw torque in B balanced by the rotors keeps the rate constant; the
    # force is fixed in W (wind), so the H-frame estimate rotates with -psi.
    tau_z = 0.01
    x0 = HOVER.copy()
    x0[11] = 1.0
    steps = [WrenchStep(T_STEP, np.inf, F_STEP_W, [0, 0, tau_z], "W")]
    cmd = hover_cmd(QUAD.weight_N - F_STEP_W[2], (0, 0, -tau_z))
    t, est, truth, F_H, x = run_open_loop(wrench_cmd=cmd, steps=steps, x0=x0)
    k = t > T_STEP + 1.0
    # The rotors' counter-torque starts at t = 0, the external torque at T_STEP: from then on the rate is
    # constant (0.85 rad/s).
    assert x[k, 11].min() > 0.8 and np.ptp(x[t > T_STEP + 0.01, 11]) < 1e-8
    wrench = np.concatenate([F_STEP_W, [0, 0, tau_z]])
    assert np.abs(est[k] - wrench).max() < 1e-3 * np.linalg.norm(wrench)
    # A log sample at t_k holds the estimate of the update at t_(k-1), which used x_measured = x(t_(k-2)).
    yaw_used = np.roll(x[:, 5], 2)[k]
    F_H_true = np.array([RollPitchYaw(0, 0, yaw).ToRotationMatrix().inverse().multiply(F_STEP_W)
                         for yaw in yaw_used])
    assert np.abs(F_H[k] - F_H_true).max() < 1e-3 * np.linalg.norm(F_STEP_W)


def test_spurious_residual_of_a_manoeuvre_scales_with_period_squared():
    # Torque-free tumbling of an asymmetric body (gyroscopic coupling, attitude changing) under a constant
    # body thrust, no external wrench: the only error is the trapezoid quadrature, O(T^2).
    x0 = HOVER.copy()
    x0[9:12] = [0.6, -0.4, 1.0]
    peaks = {}
    for T in (0.008, 0.004):
        op = MomentumObserverParams(period_s=T)
        t, est, *_ = run_open_loop(wrench_cmd=hover_cmd(), x0=x0, observer=op, duration_s=1.0)
        peaks[T] = (np.abs(est[:, :3]).max(), np.abs(est[:, 3:]).max())
    assert peaks[0.008][0] < 0.01 and peaks[0.008][1] < 0.001
    for j in range(2):
        ratio = peaks[0.008][j] / peaks[0.004][j]
        assert 3.0 < ratio < 5.0, (j, ratio, peaks)


def test_saturated_rotors_are_not_an_external_wrench():
    # A yaw torque beyond what the rotors can give at hover thrust: u1 = u3 = u_hover - tau_z / (4 k_m)
    # < 0 is clipped at u_min = 0, so thrust and yaw torque fall short of the request; the vehicle yaws
    # and sinks with what the clipped rotors really produce, and the observer fed produced_wrench_B sees
    # nothing.
    alloc = RotorAllocation(QUAD)
    cmd = hover_cmd(torque=(0.0, 0.0, 0.25))
    u = alloc.unclipped_command(cmd)
    assert u.min() < -0.15 * u.max()  # really saturating
    t, est, *_ = run_open_loop(wrench_cmd=cmd, duration_s=0.4)
    assert np.abs(est[:, :3]).max() < 0.01 and np.abs(est[:, 3:]).max() < 1e-3
    # Negative control: fed the request, the clipping shows up as a fake wrench, produced - requested
    # (+2.3 N of thrust, -0.04 N m of yaw torque), filtered by (2.20) (98 % converged after 0.4 s).
    t, est_req, *_ = run_open_loop(wrench_cmd=cmd, duration_s=0.4, feed_request=True)
    fake = QUAD_J @ np.clip(u, QUAD.u_min, QUAD.u_max) - np.concatenate([[0, 0], cmd])
    assert fake[2] > 2.0 and fake[5] < -0.03
    np.testing.assert_allclose(est_req[-1, [2, 5]], fake[[2, 5]], rtol=0.04)
