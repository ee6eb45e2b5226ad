"""Rotor geometry and allocation against the closed forms of the thesis (2.16), (A.19), (A.58)-(A.63)."""

import math

import numpy as np
import pytest

from drake_hri.geometry import (
    allocation_matrix,
    allocation_properties,
    force_map,
    hover_command,
    rotor_positions,
    solve_rotor_commands,
    torque_map,
)
from drake_hri.params import MultirotorParams

S3 = math.sqrt(3.0) / 2.0  # sin 60 deg


def appendix_a_force_columns(a, b):
    """(A.13)-(A.18) / (A.19) as printed: body force per unit C_l omega_i^2, rotor i = 1..6."""
    s, c = np.sin, np.cos
    return np.array([
        [s(b[0]), -s(a[0]) * c(b[0]), c(a[0]) * c(b[0])],
        [0.5 * s(b[1]) + S3 * s(a[1]) * c(b[1]), S3 * s(b[1]) - 0.5 * s(a[1]) * c(b[1]), c(a[1]) * c(b[1])],
        [-0.5 * s(b[2]) + S3 * s(a[2]) * c(b[2]), S3 * s(b[2]) + 0.5 * s(a[2]) * c(b[2]), c(a[2]) * c(b[2])],
        [-s(b[3]), s(a[3]) * c(b[3]), c(a[3]) * c(b[3])],
        [-0.5 * s(b[4]) - S3 * s(a[4]) * c(b[4]), -S3 * s(b[4]) + 0.5 * s(a[4]) * c(b[4]), c(a[4]) * c(b[4])],
        [0.5 * s(b[5]) - S3 * s(a[5]) * c(b[5]), -S3 * s(b[5]) - 0.5 * s(a[5]) * c(b[5]), c(a[5]) * c(b[5])],
    ]).T


def appendix_a_thrust_torque_columns(a, b, L):
    """Thrust part of (A.58)-(A.63) as printed: p_i x (R_BPi e3) per unit C_l omega_i^2."""
    s, c = np.sin, np.cos
    ca = [c(a[i]) * c(b[i]) for i in range(6)]
    return np.array([
        [0.0, -L * ca[0], -L * s(a[0]) * c(b[0])],
        [S3 * L * ca[1], -0.5 * L * ca[1],
         0.5 * L * (S3 * s(b[1]) - 0.5 * s(a[1]) * c(b[1])) - S3 * L * (0.5 * s(b[1]) + S3 * s(a[1]) * c(b[1]))],
        [S3 * L * ca[2], 0.5 * L * ca[2],
         -0.5 * L * (S3 * s(b[2]) + 0.5 * s(a[2]) * c(b[2])) - S3 * L * (-0.5 * s(b[2]) + S3 * s(a[2]) * c(b[2]))],
        [0.0, L * ca[3], -L * s(a[3]) * c(b[3])],
        [-S3 * L * ca[4], 0.5 * L * ca[4],
         0.5 * L * (S3 * s(b[4]) - 0.5 * s(a[4]) * c(b[4])) - S3 * L * (0.5 * s(b[4]) + S3 * s(a[4]) * c(b[4]))],
        [-S3 * L * ca[5], -0.5 * L * ca[5],
         -0.5 * L * (S3 * s(b[5]) + 0.5 * s(a[5]) * c(b[5])) - S3 * L * (-0.5 * s(b[5]) + S3 * s(a[5]) * c(b[5]))],
    ]).T


def random_hexarotor(rng):
    alpha = rng.uniform(-1.2, 1.2, 6)
    beta = rng.uniform(-1.2, 1.2, 6)
    base = MultirotorParams.thesis_table_5_2()
    return base.with_tilts(alpha, beta), alpha, beta


@pytest.mark.parametrize("seed", range(5))
def test_force_map_matches_appendix_a19(seed):
    params, alpha, beta = random_hexarotor(np.random.default_rng(seed))
    k_f = params.rotors[0].k_f
    np.testing.assert_allclose(force_map(params), k_f * appendix_a_force_columns(alpha, beta),
                               rtol=0, atol=1e-15)


@pytest.mark.parametrize("seed", range(5))
def test_torque_map_matches_appendix_a58_to_a63_with_the_drag_sign_of_5_7(seed):
    params, alpha, beta = random_hexarotor(np.random.default_rng(seed))
    k_f, k_m = params.rotors[0].k_f, params.rotors[0].k_m
    L = params.rotors[0].arm_length_m
    drag_sign = np.array([(-1) ** i for i in range(1, 7)])  # (5.7); appendix A prints +C_d for all
    expected = (k_f * appendix_a_thrust_torque_columns(alpha, beta, L)
                + k_m * drag_sign * appendix_a_force_columns(alpha, beta))
    np.testing.assert_allclose(torque_map(params), expected, rtol=0, atol=1e-15)
    # As printed (all +C_d) the appendix disagrees in every column: the deviation is real.
    as_printed = k_f * appendix_a_thrust_torque_columns(alpha, beta, L) + k_m * appendix_a_force_columns(alpha, beta)
    wrong = np.abs(torque_map(params) - as_printed).max(axis=0) > 1e-9
    np.testing.assert_array_equal(wrong, drag_sign < 0)


@pytest.mark.parametrize("preset", ["thesis_table_2_1", "thesis_table_3_1", "thesis_table_4_1"])
def test_quadrotor_presets_reproduce_2_16_exactly(preset):
    params = MultirotorParams.preset(preset)
    b, d, l = params.rotors[0].k_f, params.rotors[0].k_m, params.rotors[0].arm_length_m
    expected = np.array([
        [0, 0, 0, 0],
        [0, 0, 0, 0],
        [b, b, b, b],
        [0, -b * l, 0, b * l],
        [-b * l, 0, b * l, 0],
        [-d, d, -d, d],
    ])
    np.testing.assert_allclose(allocation_matrix(params), expected, rtol=0, atol=1e-18)


def test_rotor_positions_5_1():
    params = MultirotorParams.thesis_table_5_2()
    L = params.rotors[0].arm_length_m
    for i, p in enumerate(rotor_positions(params)):
        lam = i * math.pi / 3
        np.testing.assert_allclose(p, [L * math.cos(lam), L * math.sin(lam), 0.0], atol=1e-15)


def test_untilted_hexarotor_has_rank_4_and_thesis_tilts_rank_6():
    """Footnote 2 of ch. 5: a co-planar hexarotor has a rank-4 decoupling matrix."""
    assert allocation_properties(MultirotorParams.thesis_table_5_2().with_tilts(0.0, 0.0)).rank == 4
    for preset in ("thesis_table_5_2", "thesis_table_6_1"):
        props = allocation_properties(MultirotorParams.preset(preset))
        assert props.rank == 6 and props.fully_actuated
        assert np.isfinite(props.condition_number) and props.condition_number >= 1.0
    assert allocation_properties(MultirotorParams.thesis_table_2_1()).rank == 4


@pytest.mark.parametrize("preset", MultirotorParams.PRESETS)
def test_hover_command_balances_weight(preset):
    params = MultirotorParams.preset(preset)
    u = hover_command(params)
    assert np.all(u >= 0)
    np.testing.assert_allclose(allocation_matrix(params) @ u, [0, 0, params.weight_N, 0, 0, 0],
                               atol=1e-12 * params.weight_N)


def test_hover_command_is_least_effort_for_the_symmetric_quadrotor():
    params = MultirotorParams.thesis_table_2_1()
    u = hover_command(params)
    np.testing.assert_allclose(u, params.weight_N / (4 * params.rotors[0].k_f), rtol=1e-12)


def test_tilted_hover_needs_full_actuation():
    tilted = MultirotorParams.thesis_table_5_2()
    rpy = (math.radians(12), 0.0, 0.0)
    u = hover_command(tilted, rpy=rpy)
    assert np.all(u >= 0)
    with pytest.raises(ValueError, match="rank 4"):
        hover_command(tilted.with_tilts(0.0, 0.0), rpy=rpy)


def test_bounded_solution_respects_bounds_or_says_which_rotor():
    params = MultirotorParams.thesis_table_5_2()
    with pytest.raises(ValueError, match=r"rotor\(s\)"):
        solve_rotor_commands(params, [0, 0, 10 * params.weight_N, 0, 0, 0])
    # Untilted hexarotor (6 rotors, rank 4: a 2-D null space): a 7 N m roll torque whose least-norm
    # command is negative on rotors 5, 6 but which is feasible by moving thrust between the rotors.
    flat = params.with_tilts(0.0, 0.0)
    w = np.array([0, 0, flat.weight_N, 7.0, 0, 0])
    J = allocation_matrix(flat)
    assert (np.linalg.pinv(J) @ w).min() < 0
    u = solve_rotor_commands(flat, w)
    assert np.all(u >= flat.u_min - 1e-6) and np.all(u <= flat.u_max + 1e-6)
    np.testing.assert_allclose(J @ u, w, atol=1e-9 * flat.weight_N)
    # Physically impossible: the +y rotors alone would need more than the whole weight's thrust.
    with pytest.raises(ValueError, match=r"rotor\(s\)"):
        solve_rotor_commands(flat, [0, 0, flat.weight_N, 9.0, 0, 0])
