"""RotorAllocation: inverse allocation, clipping, the produced wrench, saturation flags, errors."""

import numpy as np
import pytest

from drake_hri.control.allocation import RotorAllocation
from drake_hri.geometry import allocation_matrix
from drake_hri.params import MultirotorParams


def outputs(system, wrench):
    context = system.CreateDefaultContext()
    system.wrench_cmd_input.FixValue(context, wrench)
    return (system.rotor_command_output.Eval(context), system.produced_wrench_output.Eval(context),
            system.saturation_output.Eval(context))


def test_ports_and_feedthrough():
    quad = RotorAllocation(MultirotorParams.thesis_table_2_1())
    hexa = RotorAllocation(MultirotorParams.thesis_table_5_2())
    assert (quad.wrench_size, quad.fully_actuated) == (4, False)
    assert (hexa.wrench_size, hexa.fully_actuated) == (6, True)
    for system, n in ((quad, 4), (hexa, 6)):
        assert system.wrench_cmd_input.get_name() == "wrench_cmd"
        assert system.rotor_command_output.size() == n
        assert system.produced_wrench_output.get_name() == "produced_wrench_B"
        assert system.produced_wrench_output.size() == 6
        assert system.saturation_output.size() == n
        for k in range(3):
            assert system.HasDirectFeedthrough(0, k)


def test_hexarotor_inverts_jbar_exactly_inside_the_bounds():
    params = MultirotorParams.thesis_table_5_2()
    system = RotorAllocation(params)
    rng = np.random.default_rng(0)
    J = allocation_matrix(params)
    for _ in range(10):
        u_true = rng.uniform(0.2, 0.8, 6) * params.u_max
        u, wrench, sat = outputs(system, J @ u_true)
        np.testing.assert_allclose(u, u_true, rtol=1e-9)
        np.testing.assert_allclose(wrench, J @ u_true, rtol=1e-12, atol=1e-12)
        np.testing.assert_array_equal(sat, 0)


def test_quadrotor_takes_thrust_and_torques_of_2_16():
    params = MultirotorParams.thesis_table_2_1()
    system = RotorAllocation(params)
    b, d, l = params.rotors[0].k_f, params.rotors[0].k_m, params.rotors[0].arm_length_m
    thrust, tau = 12.0, np.array([0.1, -0.2, 0.01])
    u, wrench, sat = outputs(system, np.concatenate([[thrust], tau]))
    # (2.16) by hand.
    np.testing.assert_allclose(b * u.sum(), thrust, rtol=1e-12)
    np.testing.assert_allclose(b * l * (u[3] - u[1]), tau[0], rtol=1e-12)
    np.testing.assert_allclose(b * l * (u[2] - u[0]), tau[1], rtol=1e-12)
    np.testing.assert_allclose(d * (u[1] + u[3] - u[0] - u[2]), tau[2], rtol=1e-12)
    np.testing.assert_allclose(wrench, [0, 0, thrust, *tau], atol=1e-12)


def test_saturation_is_reported_and_the_produced_wrench_is_what_the_clipped_rotors_make():
    params = MultirotorParams.thesis_table_2_1()
    system = RotorAllocation(params)
    J = allocation_matrix(params)
    request = np.array([4 * params.weight_N, 0.0, 0.0, 0.0])  # beyond thrust-to-weight 3
    u, wrench, sat = outputs(system, request)
    np.testing.assert_allclose(u, params.u_max)
    np.testing.assert_array_equal(sat, 1)
    np.testing.assert_allclose(wrench, J @ params.u_max, rtol=1e-12, atol=1e-12)  # torques cancel to ~1e-16
    assert wrench[2] < request[0]
    u, wrench, sat = outputs(system, np.array([-1.0, 0.0, 0.0, 0.0]))
    np.testing.assert_array_equal(u, 0.0)
    np.testing.assert_array_equal(sat, -1)
    np.testing.assert_array_equal(wrench, 0.0)


def test_singular_layout_is_refused_with_its_rank():
    params = MultirotorParams.thesis_table_5_2()
    # Only rotor 1 tilted: the axes are no longer parallel, yet the force map adds just one direction.
    odd = params.with_tilts([0.3, 0, 0, 0, 0, 0], 0.0)
    rank = np.linalg.matrix_rank(allocation_matrix(odd))
    assert rank not in (4, 6)
    with pytest.raises(ValueError, match=f"rank {rank}"):
        RotorAllocation(odd)


def test_nan_command_is_an_error_naming_the_port():
    """The saturation flags refuse a non-finite command (the C++ rotor_command passes it through: every
    controller below refuses to publish one)."""
    system = RotorAllocation(MultirotorParams.thesis_table_5_2())
    context = system.CreateDefaultContext()
    system.wrench_cmd_input.FixValue(context, [np.nan, 0, 0, 0, 0, 0])
    with pytest.raises(ValueError, match=r"RotorAllocation\(.*\)\.wrench_cmd: non-finite"):
        system.saturation_output.Eval(context)


def _controllers():
    """(controller, its fixed inputs) of every controller of the library, at a hover sample."""
    from drake_hri.control.astc import AdaptiveSuperTwistingController, FullyActuatedAstcController
    from drake_hri.control.feedback_linearization import FeedbackLinearizationController
    from drake_hri.control.geometric import GeometricController
    from drake_hri.control.near_hover import NearHoverController
    quad, hexa = MultirotorParams.thesis_table_3_1(), MultirotorParams.thesis_table_5_2()
    position = np.zeros(15)
    position[2] = 1.0
    attitude = np.zeros(15)
    common = {"position_reference": position, "attitude_reference": attitude}
    return [(GeometricController(quad), dict(common, wrench_dis_B=np.zeros(6))),
            (NearHoverController(quad), dict(common, wrench_ext_H=np.zeros(6))),
            (AdaptiveSuperTwistingController(quad), dict(common, pddot_measured_W=np.zeros(3))),
            (FullyActuatedAstcController(hexa), common),
            (FeedbackLinearizationController(hexa, period_s=1e-3), common)]


@pytest.mark.parametrize("index", range(5), ids=["geometric", "near_hover", "astc", "astc_fully_actuated",
                                                 "feedback_linearization"])
def test_no_controller_publishes_a_non_finite_command(index):
    """A position error of 1e308 m is finite, but the gains take the command past the largest double: the
    update refuses it, naming the inputs, instead of handing inf or NaN to the allocation."""
    controller, inputs = _controllers()[index]
    context = controller.CreateDefaultContext()
    x = np.zeros(12)
    x[0] = 1e308
    x_port = "x" if controller.HasInputPort("x") else "x_measured"
    controller.GetInputPort(x_port).FixValue(context, x)
    for name, value in inputs.items():
        controller.GetInputPort(name).FixValue(context, value)
    with pytest.raises(ValueError, match=r"the command computed .*is non-finite, from the finite inputs"):
        controller.EvalUniquePeriodicDiscreteUpdate(context)


def test_more_rotors_than_rank_uses_the_least_norm_solution():
    params = MultirotorParams.thesis_table_5_2().with_tilts(0.0, 0.0)  # 6 rotors, rank 4
    system = RotorAllocation(params)
    assert system.wrench_size == 4
    w = np.array([params.weight_N, 0.2, -0.1, 0.05])
    u, wrench, _ = outputs(system, w)
    np.testing.assert_allclose(wrench[2:], w, rtol=1e-12, atol=1e-12)
    A = allocation_matrix(params)[2:]
    # Least norm: u is in the row space of A.
    np.testing.assert_allclose(u, A.T @ np.linalg.lstsq(A @ A.T, w, rcond=None)[0], rtol=1e-9)


def test_each_output_alone_is_the_clipped_least_norm_allocation():
    """Every output, evaluated on its own fresh context, against numpy: u = clip(pinv(Jbar) w), Jbar u and
    the clipping signs, on a request that saturates some rotors at each bound and leaves the others free."""
    params = MultirotorParams.thesis_table_5_2()
    J = allocation_matrix(params)
    system = RotorAllocation(params)
    request = np.array([8.0, 0.0, 1.6 * params.weight_N, 0.0, 0.0, 6.0])
    raw = np.linalg.pinv(J) @ request
    u_min, u_max = np.asarray(params.u_min), np.asarray(params.u_max)
    expected_sat = (raw > u_max).astype(float) - (raw < u_min).astype(float)
    assert 0 < np.count_nonzero(expected_sat) < params.num_rotors  # a mix of clipped and free rotors
    u = np.clip(raw, u_min, u_max)
    for port, expected in ((system.rotor_command_output, u), (system.produced_wrench_output, J @ u),
                           (system.saturation_output, expected_sat)):
        context = system.CreateDefaultContext()
        system.wrench_cmd_input.FixValue(context, request)
        np.testing.assert_allclose(port.Eval(context), expected, rtol=1e-12, atol=1e-9)


def test_flags_of_logged_unclipped_samples_are_the_saturation_output():
    """The station logs ``unclipped_command`` (C++) and derives the flags from its samples: for requests
    inside, above and below the rotor box (one at u_max to round-off), of_samples gives the saturation
    output row by row; the unclipped command is the request's own rotor commands."""
    from drake_hri.wrench_set import TorquePriorityAllocation
    rng = np.random.default_rng(3)
    for params, system in ((MultirotorParams.thesis_table_2_1(), None), (MultirotorParams.thesis_table_6_1(), "tpa")):
        system = RotorAllocation(params) if system is None else TorquePriorityAllocation(params)
        context = system.CreateDefaultContext()
        J = allocation_matrix(params)
        commands = rng.uniform(-0.5, 1.5, (20, params.num_rotors)) * params.u_max
        commands[0] = params.u_max
        raw, flags = [], []
        for u in commands:
            w = J @ u if system.wrench_size == 6 else (J @ u)[2:]
            system.wrench_cmd_input.FixValue(context, w)
            raw.append(system.unclipped_command_output.Eval(context).copy())
            flags.append(system.saturation_output.Eval(context).copy())
        np.testing.assert_allclose(raw, commands, rtol=1e-9, atol=1e-6 * params.u_max.max())
        np.testing.assert_array_equal(system.saturation_flags.of_samples(np.array(raw)), np.array(flags))
        assert np.any(np.array(flags) == 1) and np.any(np.array(flags) == -1) and np.any(np.array(flags) == 0)


@pytest.mark.parametrize("params", [MultirotorParams.thesis_table_2_1(), MultirotorParams.thesis_table_5_2()],
                         ids=["quadrotor", "hexarotor"])
def test_the_command_read_as_a_block_of_a_wider_input_gives_the_same_numbers(params):
    """``wrench_cmd_block``: the command as columns 3.. of a 20-entry input (a controller's published state) gives
    bit-identical unclipped and clipped commands; indices that do not fit are refused."""
    from pydrake.systems.framework import DiagramBuilder
    from drake_hri.control.allocation import add_rotor_allocation
    m = RotorAllocation(params).wrench_size
    block = range(3, 3 + m)
    builder = DiagramBuilder()
    alone = add_rotor_allocation(builder, "alone", params)
    wide = add_rotor_allocation(builder, "wide", params, wrench_cmd_block=(20, block))
    assert alone.wrench_cmd_block is None and wide.wrench_cmd_inputs[0].size() == 20
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    rng = np.random.default_rng(8)
    hover = params.weight_N
    for _ in range(50):
        state = rng.standard_normal(20) * 100.0   # the other entries of the state never reach the command
        state[list(block)] = rng.uniform(-1.0, 1.0, m) * (hover if m == 4 else 5.0) + (
            [hover, 0, 0, 0] if m == 4 else [0, 0, hover, 0, 0, 0])
        for systems, value in ((alone, state[list(block)]), (wide, state)):
            systems.wrench_cmd_inputs[0].FixValue(diagram.GetMutableSubsystemContext(
                systems.wrench_cmd_inputs[0].get_system(), context), value)
        for port in ("unclipped_command_output", "rotor_command_output", "produced_wrench_output"):
            a, b = (getattr(s, port) for s in (alone, wide))
            np.testing.assert_array_equal(b.Eval(diagram.GetSubsystemContext(b.get_system(), context)),
                                          a.Eval(diagram.GetSubsystemContext(a.get_system(), context)))
    for bad in ((20, range(18, 18 + m)), (20, list(reversed(block))), (20, range(m - 1))):
        with pytest.raises(ValueError, match="wrench_cmd_block"):
            add_rotor_allocation(DiagramBuilder(), "bad", params, wrench_cmd_block=bad)
