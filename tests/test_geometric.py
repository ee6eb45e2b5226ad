"""GeometricController (3.22-3.27): desired attitude and its derivatives against finite differences, hover
equilibrium and disturbance feedforward by hand, table 3.1 gains, a closed-loop step with the Drake plant,
and bad input."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from drake_hri.control.allocation import RotorAllocation
from drake_hri.control.geometric import GeometricController, GeometricControllerParams, desired_attitude
from drake_hri.params import MultirotorParams
from drake_hri.plant import AddMultirotor
from drake_hri.so3 import vee
from drake_hri.trajectories import HoverReference, ReferenceSource

PARAMS = MultirotorParams.thesis_table_3_1()


def force_and_heading(t):
    """A smooth desired force [N] and heading [rad] with their first two derivatives."""
    F = np.array([np.sin(t), 0.5 * np.cos(2 * t), 14.0 + np.sin(3 * t)])
    F1 = np.array([np.cos(t), -np.sin(2 * t), 3 * np.cos(3 * t)])
    F2 = np.array([-np.sin(t), -2 * np.cos(2 * t), -9 * np.sin(3 * t)])
    psi = 0.3 * np.sin(t) + 0.2
    return F, F1, F2, psi, 0.3 * np.cos(t), -0.3 * np.sin(t)


def test_desired_attitude_and_derivatives():
    t, h = 0.7, 1e-5
    R, w, wdot = desired_attitude(*force_and_heading(t))
    F, _, _, psi = force_and_heading(t)[:4]
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-14)
    np.testing.assert_allclose(R[:, 2], F / np.linalg.norm(F), atol=1e-14)  # (3.23)
    # (3.24): x_d lies in the vertical plane of the heading.
    assert abs(np.cross(R[:, 0], [np.cos(psi), np.sin(psi), 0.0]) @ R[:, 2]) < 1e-14
    Rp, wp, _ = desired_attitude(*force_and_heading(t + h))
    Rm, wm, _ = desired_attitude(*force_and_heading(t - h))
    w_fd = vee(0.5 * (R.T @ (Rp - Rm) / (2 * h) - ((Rp - Rm) / (2 * h)).T @ R))
    np.testing.assert_allclose(w, w_fd, atol=1e-8)
    np.testing.assert_allclose(wdot, (wp - wm) / (2 * h), atol=1e-6)


def controller_outputs(x, dis=np.zeros(6), ref_p=(0, 0, 1), gains=None):
    ctrl = GeometricController(PARAMS, gains)
    context = ctrl.CreateDefaultContext()
    ref = np.zeros(15)
    ref[:3] = ref_p
    ctrl.position_reference_input.FixValue(context, ref)
    ctrl.attitude_reference_input.FixValue(context, np.zeros(15))
    ctrl.x_measured_input.FixValue(context, x)
    ctrl.wrench_dis_input.FixValue(context, dis)
    simulator = Simulator(ctrl, context)
    simulator.AdvanceTo(0.0)
    c = simulator.get_context()
    return ctrl.wrench_cmd_output.Eval(c), ctrl.F_cmd_W_output.Eval(c), ctrl.rpy_d_output.Eval(c)


def test_hover_equilibrium_and_feedforward():
    x = np.zeros(12)
    x[2] = 1.0
    wrench, F, rpy_d = controller_outputs(x)
    np.testing.assert_allclose(wrench, [PARAMS.weight_N, 0, 0, 0], atol=1e-12)
    np.testing.assert_allclose(rpy_d, 0.0, atol=1e-14)
    # Disturbance feedforward (3.22), (3.27): a 1 N disturbance along x_B and a torque are cancelled.
    wrench, F, rpy_d = controller_outputs(x, dis=np.array([1.0, 0, 0, 0.01, -0.02, 0.03]))
    np.testing.assert_allclose(F, [-1.0, 0.0, PARAMS.weight_N], atol=1e-12)
    assert rpy_d[1] == pytest.approx(np.arctan2(-1.0, PARAMS.weight_N), abs=1e-12)  # pitch back
    gains_no_ff = GeometricControllerParams(disturbance_feedforward=False)
    wrench_noff, F_noff, _ = controller_outputs(x, dis=np.array([1.0, 0, 0, 0.01, -0.02, 0.03]), gains=gains_no_ff)
    np.testing.assert_allclose(F_noff, [0, 0, PARAMS.weight_N], atol=1e-12)
    # A position error below the reference pushes up by K_p e_p plus the integral's first step K_i e_p T.
    x_low = x.copy()
    x_low[2] = 0.9
    _, F, _ = controller_outputs(x_low)
    assert F[2] == pytest.approx(PARAMS.weight_N + 25.0 * 0.1 + 2.0 * 0.1 * 0.008, rel=1e-12)


def test_table_3_1_gains_are_the_default():
    g = GeometricControllerParams()
    assert g.K_d_Nspm == [5.0] * 3 and g.K_p_Npm == [25.0] * 3 and g.K_i_Npms == [2.0] * 3
    assert g.K_w_Nms == [0.5] * 3 and g.K_r_Nm == [1.2] * 3 and g.K_ir_Nmps == [0.2] * 3
    ctrl = GeometricController(PARAMS)
    for i in range(ctrl.num_input_ports()):
        for o in range(ctrl.num_output_ports()):
            assert not ctrl.HasDirectFeedthrough(i, o)


def hover_loop(reference, p0):
    """The geometric controller flying the Drake plant (no disturbance estimate), from rest at p0."""
    builder = DiagramBuilder()
    vehicle = AddMultirotor(builder, PARAMS, num_external_force_inputs=0)
    ctrl = builder.AddSystem(GeometricController(PARAMS))
    alloc = builder.AddSystem(RotorAllocation(PARAMS))
    source = builder.AddSystem(ReferenceSource(reference))
    zero = builder.AddSystem(ConstantVectorSource(np.zeros(6)))
    builder.Connect(source.get_output_port(0), ctrl.position_reference_input)
    builder.Connect(source.get_output_port(1), ctrl.attitude_reference_input)
    builder.Connect(vehicle.state_output, ctrl.x_measured_input)
    builder.Connect(zero.get_output_port(), ctrl.wrench_dis_input)
    builder.Connect(ctrl.wrench_cmd_output, alloc.wrench_cmd_input)
    builder.Connect(alloc.rotor_command_output, vehicle.rotor_command_input)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    x0 = np.zeros(12)
    x0[:3] = p0
    vehicle.set_thesis_state(simulator.get_mutable_context(), x0)
    return diagram, vehicle, simulator


def test_closed_loop_step_with_the_drake_plant():
    diagram, vehicle, simulator = hover_loop(HoverReference([0.0, 0.0, 1.0], yaw=0.3), [0.3, -0.2, 0.8])
    simulator.AdvanceTo(8.0)
    x = vehicle.state_output.Eval(diagram.GetSubsystemContext(vehicle.adapter, simulator.get_context()))
    # Linearised about hover with these gains the slowest position mode decays at 1.7 1/s (and the integral
    # modes are slow but start from zero): after 8 s the 0.4 m error is below 2 cm and yaw has converged.
    assert np.linalg.norm(x[:3] - [0, 0, 1.0]) < 0.02
    assert x[5] == pytest.approx(0.3, abs=0.01)


def test_bad_input():
    with pytest.raises(ValueError, match="K_p_Npm"):
        GeometricControllerParams(K_p_Npm=[25.0, -1.0, 25.0])
    with pytest.raises(ValueError, match="K_r_Nm"):
        GeometricControllerParams(K_r_Nm=[1.2, 1.2])
    with pytest.raises(ValueError, match="period_s"):
        GeometricControllerParams(period_s=0.0)
    x = np.zeros(12)
    x[0] = np.nan
    with pytest.raises(Exception, match="non-finite"):
        controller_outputs(x)


def test_table_3_1_gains_need_the_desired_angular_velocity(monkeypatch):
    """Negative test of the w_d design choice: with w_d = wdot_d = 0 the same loop is unstable (linearised
    about hover a pair of poles at +0.68 +- 3.40j 1/s), so a 0.1 m offset grows instead of decaying."""
    import drake_hri.control.geometric as geometric

    exact = geometric._desired_frame

    def without_rates(*args):
        b1, b2, b3, _, _ = exact(*args)
        return b1, b2, b3, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)

    # The compiled tick cannot call a Python function: run its Python original, which looks the frame up.
    monkeypatch.setattr(geometric, "_desired_frame", without_rates)
    monkeypatch.setattr(geometric, "_step", geometric._step.py_func)
    diagram, vehicle, simulator = hover_loop(HoverReference([0.0, 0.0, 1.0]), [0.1, 0.0, 1.0])
    peak = 0.0
    for t in np.arange(0.5, 6.01, 0.5):
        simulator.AdvanceTo(t)
        x = vehicle.state_output.Eval(diagram.GetSubsystemContext(vehicle.adapter, simulator.get_context()))
        peak = max(peak, abs(x[0]))
        if peak > 1.0:
            break
    assert peak > 1.0  # grew tenfold (e^{0.68 t}: about 60x by 6 s)
