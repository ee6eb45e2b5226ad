"""NearHoverController (2.26, 2.28, 2.32, 2.34-2.44): closed forms, force balance, PD steady state."""

import math

import numpy as np
import pytest
from pydrake.math import RollPitchYaw
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput

from drake_hri.control.allocation import RotorAllocation
from drake_hri.control.near_hover import NearHoverController, NearHoverGains
from drake_hri.disturbances import ExternalWrenchSchedule, WrenchStep
from drake_hri.params import MultirotorParams
from drake_hri.plant import AddMultirotor
from drake_hri.station.scenario import default_simulator_config
from drake_hri.sensors import StateMeasurement
from drake_hri.trajectories import HoverReference, ReferenceSource

QUAD = MultirotorParams.thesis_table_2_1()
P0 = np.array([0.0, 0.0, 1.0])
F_WIND_H = np.array([1.38, 1.38, -0.42])


def refs(p=P0, yaw=0.0):
    ref = HoverReference(p, yaw=yaw)
    return ref.position(0.0).reshape(15), ref.attitude(0.0).reshape(15)


def hover_state(yaw=0.0):
    x = np.zeros(12)
    x[:3] = P0
    x[5] = yaw
    return x


@pytest.mark.parametrize("kwargs, field", [
    (dict(period_s=0.0), "period_s"),
    (dict(kp_position=[1.0, -1.0, 1.0]), "kp_position"),
    (dict(kd_position=[1.0, 1.0]), "kd_position"),
    (dict(kp_attitude=[0.0, 1.0, 1.0]), "kp_attitude"),
    (dict(kd_attitude=[1.0, float("inf"), 1.0]), "kd_attitude"),
])
def test_bad_gains_raise(kwargs, field):
    with pytest.raises(ValueError, match=field):
        NearHoverGains(**kwargs)


def test_ports_and_no_direct_feedthrough():
    c = NearHoverController(QUAD)
    assert [c.get_input_port(i).get_name() for i in range(c.num_input_ports())] == [
        "x_measured", "position_reference", "attitude_reference", "wrench_ext_H"]
    assert [(c.get_output_port(i).get_name(), c.get_output_port(i).size())
            for i in range(c.num_output_ports())] == [("wrench_cmd", 4), ("attitude_desired", 3),
                                                    ("published_state", 7)]
    for i in range(c.num_input_ports()):
        for o in range(c.num_output_ports()):
            assert not c.HasDirectFeedthrough(i, o)


def test_at_the_reference_it_commands_the_weight():
    c = NearHoverController(QUAD, compensate=True)
    out = c.control(hover_state(0.4), *refs(yaw=0.4), np.zeros(6))
    np.testing.assert_allclose(out, [QUAD.weight_N, 0, 0, 0, 0, 0, 0.4], atol=1e-12)


def test_position_loop_closed_form():
    # 0.1 m below and 0.2 m behind (x) the reference, level, at rest, yaw 0: a = K_p e, rho from (2.26),
    # and with Delta(yaw 0) = diag(1, -1) (2.28) gives sin(theta_d) = m a_x / rho, sin(phi_d) = -m a_y / rho.
    g = NearHoverGains()
    c = NearHoverController(QUAD, g, compensate=False)
    x = hover_state()
    x[0], x[1], x[2] = -0.2, 0.05, 0.9
    out = c.control(x, *refs(), np.zeros(6))
    a = np.array(g.kp_position) * (P0 - x[:3])
    rho = QUAD.mass_kg * (QUAD.gravity_mps2 + a[2])
    assert out[0] == pytest.approx(rho, rel=1e-12)
    assert out[5] == pytest.approx(math.asin(a[0] / rho * QUAD.mass_kg), rel=1e-12)
    assert out[4] == pytest.approx(math.asin(-a[1] / rho * QUAD.mass_kg), rel=1e-12)
    # Physics: the thrust direction Ry(theta_d) Rx(phi_d) e3 times rho gives m a horizontally.
    f = rho * RollPitchYaw(out[4], out[5], 0).ToRotationMatrix().multiply([0, 0, 1])
    np.testing.assert_allclose(f[:2], QUAD.mass_kg * a[:2], rtol=1e-3)


def test_attitude_loop_is_2_32():
    # Rolled by 0.1 rad with body rates, reference level: tau = T^-1 I (k_d (0 - T w) + k_p (0 - Theta)).
    g = NearHoverGains()
    c = NearHoverController(QUAD, g, compensate=False)
    x = hover_state()
    x[3:6] = [0.1, -0.05, 0.0]
    x[9:12] = [0.2, 0.1, -0.3]
    out = c.control(x, *refs(), np.zeros(6))
    # phi_d, theta_d are zero at the reference position (no acceleration demanded).
    np.testing.assert_allclose(out[4:6], 0.0, atol=1e-15)
    from drake_hri.so3 import euler_rate_matrix
    T = euler_rate_matrix(x[3:6])
    expected = np.linalg.solve(T, QUAD.inertia_matrix @ (
        np.array(g.kd_attitude) * -(T @ x[9:12]) + np.array(g.kp_attitude) * -x[3:6]))
    np.testing.assert_allclose(out[1:4], expected, rtol=1e-12)


def test_compensation_thrust_vector_cancels_the_estimated_force():
    # At the reference with F_ext_H known: rho Ry(theta_d) Rx(phi_d) e3 = m g e3 - F_ext_H up to the
    # small-angle factor of (2.43) (1 / cos(theta_c) on the y component: < 1 % here).
    c = NearHoverController(QUAD, compensate=True)
    wrench = np.concatenate([F_WIND_H, [0.01, -0.02, 0.005]])
    x = hover_state()
    out = c.control(x, *refs(), wrench)
    F = np.array([0.0, 0.0, QUAD.weight_N]) - F_WIND_H
    assert out[4] == pytest.approx(-math.atan(F[1] / F[2]), rel=1e-12)
    assert out[5] == pytest.approx(math.atan(F[0] / F[2]), rel=1e-12)
    # Thrust is commanded for the current (level) attitude; at the commanded one it would be F_z / cos.
    rho = out[0] / (math.cos(out[4]) * math.cos(out[5]))
    f = rho * RollPitchYaw(out[4], out[5], 0).ToRotationMatrix().multiply([0, 0, 1])
    np.testing.assert_allclose(f, F, rtol=0.01)
    # Torque: (2.32) towards the compensation angles (T = I when level) minus tau_ext (2.31).
    kp = np.array(NearHoverGains().kp_attitude)
    expected = QUAD.inertia_matrix @ (kp * [out[4], out[5], 0.0]) - wrench[3:]
    np.testing.assert_allclose(out[1:4], expected, rtol=1e-12)
    off = NearHoverController(QUAD, compensate=False).control(x, *refs(), wrench)
    np.testing.assert_allclose(off, [QUAD.weight_N, 0, 0, 0, 0, 0, 0], atol=1e-12)


def test_nan_state_raises():
    x = hover_state()
    x[4] = np.nan
    with pytest.raises(ValueError, match="x_measured"):
        NearHoverController(QUAD).control(x, *refs(), np.zeros(6))


def _hold_hover_under_wind(compensate, duration_s=6.0):
    """Closed loop with the *true* wind fed as the estimate (isolates the controller from the observer)."""
    gains = NearHoverGains()
    b = DiagramBuilder()
    m = AddMultirotor(b, QUAD)
    alloc = b.AddSystem(RotorAllocation(QUAD))
    meas = b.AddSystem(StateMeasurement(gains.period_s))
    ctrl = b.AddSystem(NearHoverController(QUAD, gains, compensate=compensate))
    ref = b.AddSystem(ReferenceSource(HoverReference(P0)))
    wind = b.AddSystem(ExternalWrenchSchedule(m.body.index(), [WrenchStep(0.0, np.inf, F_WIND_H, frame="H")]))
    known = b.AddSystem(ConstantVectorSource(np.concatenate([F_WIND_H, np.zeros(3)])))
    b.Connect(m.state_output, wind.x_input)
    b.Connect(wind.spatial_forces_output, m.external_force_inputs[0])
    b.Connect(m.state_output, meas.x_input)
    b.Connect(meas.x_measured_output, ctrl.x_measured_input)
    b.Connect(ref.GetOutputPort("position_reference"), ctrl.position_reference_input)
    b.Connect(ref.GetOutputPort("attitude_reference"), ctrl.attitude_reference_input)
    b.Connect(known.get_output_port(), ctrl.wrench_ext_H_input)
    b.Connect(ctrl.wrench_cmd_output, alloc.wrench_cmd_input)
    b.Connect(alloc.rotor_command_output, m.rotor_command_input)
    log = LogVectorOutput(m.state_output, b, 0.05)
    sim = Simulator(b.Build())
    ApplySimulatorConfig(default_simulator_config(max_step_s=0.008, accuracy=1e-6), sim)
    x0 = hover_state()
    m.set_thesis_state(sim.get_mutable_context(), x0)
    meas.latch_initial_sample(sim.get_mutable_context())
    sim.Initialize()
    sim.AdvanceTo(duration_s)
    return log.FindLog(sim.get_context()).data().T


def test_uncompensated_steady_error_is_F_over_m_kp():
    # PD without integral action: at equilibrium m K_p e = F_ext (W = H at yaw 0), per axis.
    x = _hold_hover_under_wind(compensate=False)
    kp = np.array(NearHoverGains().kp_position)
    np.testing.assert_allclose(x[-1, :3] - P0, F_WIND_H / (QUAD.mass_kg * kp), rtol=0.02)
    np.testing.assert_allclose(x[-1, 5], 0.0, atol=1e-6)  # yaw held


def test_compensated_with_the_true_wind_holds_the_reference():
    x = _hold_hover_under_wind(compensate=True)
    # Residual: the 1 / cos(theta_c) = 0.9 % error of (2.43) on F_y, 0.013 N / 6.25 = 2 mm.
    assert np.linalg.norm(x[-1, :3] - P0) < 0.005
