"""Rotor geometry and the allocation matrix Jbar = [F; H] of a multirotor (thesis 5.1-5.13, 2.16, A.19).

For rotor i with arm angle lambda_i, arm length L_i and tilts alpha_i, beta_i:

* position  ``p_i = Rz(lambda_i) [L_i, 0, 0]^T``                         (5.1)
* axis frame ``R_BPi = Rz(lambda_i) Rx(alpha_i) Ry(beta_i)``              (5.2)
* force      ``F[:, i] = k_f R_BPi e3``                                   (5.5, 5.13)
* torque     ``H[:, i] = k_f p_i x (R_BPi e3) + s_i k_m R_BPi e3``        (5.6-5.10)

so that the body wrench of the rotors is ``[f_B; tau_B] = Jbar u`` with ``u_i = omega_i^2`` (5.11). For the
quadrotor presets Jbar reproduces (2.16) exactly; for the hexarotor it reproduces appendix A (A.19 and
A.58-A.63) once the drag sign (-1)^i of (5.7), which the appendix drops, is restored.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from pydrake.math import RotationMatrix, RollPitchYaw
from pydrake.solvers import ClarabelSolver, MathematicalProgram

from drake_hri.params import MultirotorParams



def rotor_rotation(rotor) -> RotationMatrix:
    """R_BP of one rotor, (5.2): Rz(lambda) Rx(alpha) Ry(beta)."""
    return (RotationMatrix.MakeZRotation(rotor.arm_angle_rad)
            @ RotationMatrix.MakeXRotation(rotor.alpha_rad)
            @ RotationMatrix.MakeYRotation(rotor.beta_rad))


def rotor_positions(params: MultirotorParams) -> np.ndarray:
    """(n, 3) rotor centres in B, (5.1) [m]."""
    return np.array([r.arm_length_m * np.array([np.cos(r.arm_angle_rad), np.sin(r.arm_angle_rad), 0.0])
                     for r in params.rotors])


def rotor_axes(params: MultirotorParams, alpha=None, beta=None) -> np.ndarray:
    """(n, 3) unit thrust directions z_Pi = R_BPi e3 in B: the third column of (5.2) / (A.9),
    ``Rz(lambda_i) [sin b, -sin a cos b, cos a cos b]``.

    ``alpha``, ``beta`` (length n) override the rotors' tilts; they may hold ``AutoDiffXd`` (the result is
    then an object array), which is how :mod:`drake_hri.design` gets exact gradients of Jbar.
    """
    n = params.num_rotors
    alpha = [r.alpha_rad for r in params.rotors] if alpha is None else alpha
    beta = [r.beta_rad for r in params.rotors] if beta is None else beta
    rows = []
    for rotor, a, b in zip(params.rotors, alpha, beta):
        c, s = math.cos(rotor.arm_angle_rad), math.sin(rotor.arm_angle_rad)
        lx, ly, lz = np.sin(b), -np.sin(a) * np.cos(b), np.cos(a) * np.cos(b)
        rows.append([c * lx - s * ly, s * lx + c * ly, lz])
    axes = np.array(rows)
    return axes if axes.dtype == object else axes.astype(float).reshape(n, 3)


def force_map(params: MultirotorParams, alpha=None, beta=None) -> np.ndarray:
    """F (3 x n) of (5.13): body-frame rotor force per unit u [N / (rad/s)^2] (tilts as in rotor_axes)."""
    k_f = np.array([r.k_f for r in params.rotors])
    return rotor_axes(params, alpha, beta).T * k_f


def torque_map(params: MultirotorParams, alpha=None, beta=None) -> np.ndarray:
    """H (3 x n) of (5.10): body-frame torque about the centre of mass per unit u [N m / (rad/s)^2],
    ``k_f p_i x z_Pi + s_i k_m z_Pi`` (5.6)-(5.8) with the drag sign of (5.7)."""
    axes = rotor_axes(params, alpha, beta)
    k_f = np.array([r.k_f for r in params.rotors])
    drag = np.array([r.spin * r.k_m for r in params.rotors])
    return (np.cross(rotor_positions(params), axes) * k_f[:, None] + axes * drag[:, None]).T


def allocation_matrix(params: MultirotorParams, alpha=None, beta=None) -> np.ndarray:
    """Jbar = [F; H] (6 x n): u = omega^2 -> [f_B (N); tau_B (N m)], body frame, about the centre of mass.

    ``alpha``, ``beta`` optionally override the tilts (float or AutoDiffXd, see :func:`rotor_axes`).
    """
    return np.vstack([force_map(params, alpha, beta), torque_map(params, alpha, beta)])


@dataclasses.dataclass(frozen=True)
class AllocationProperties:
    """Rank, singular values and condition number of Jbar (sec 5.4.1)."""

    rank: int
    singular_values: np.ndarray
    condition_number: float
    fully_actuated: bool


def allocation_properties(params: MultirotorParams, rtol: float = 1e-9) -> AllocationProperties:
    """Numerical rank (singular values above ``rtol`` times the largest) and conditioning of Jbar.

    Rows are scaled to [N] and [N m / m_arm] (torque rows divided by the mean arm length) so that the
    condition number compares force and torque authority in the same unit.
    """
    J = allocation_matrix(params)
    arm = np.mean([r.arm_length_m for r in params.rotors])
    scaled = np.vstack([J[:3], J[3:] / arm])
    s = np.linalg.svd(scaled, compute_uv=False)
    rank = int(np.sum(s > rtol * s[0]))
    cond = float(s[0] / s[min(5, len(s) - 1)]) if rank == 6 else float("inf")
    return AllocationProperties(rank=rank, singular_values=s, condition_number=cond,
                                fully_actuated=rank == 6)


def solve_rotor_commands(params: MultirotorParams, wrench_B, *, enforce_bounds: bool = True):
    """Least-effort u (min |u|^2) with Jbar u = wrench_B and u_min <= u <= u_max, or ValueError saying why not.

    The equality is imposed on the range of Jbar: a wrench with a component outside it (e.g. a lateral
    body force for a quadrotor) is refused with that component's size. The least-norm solution
    ``pinv(Jbar) wrench_B`` is returned when it respects the bounds (then it is the optimum, and exact);
    otherwise the bounded QP is solved once, off the hot path, with Drake's MathematicalProgram and
    Clarabel.
    """
    wrench_B = np.asarray(wrench_B, dtype=float).reshape(6)
    J = allocation_matrix(params)
    U, s, _ = np.linalg.svd(J)
    rank = int(np.sum(s > 1e-9 * s[0]))
    Ur = U[:, :rank]
    outside = wrench_B - Ur @ (Ur.T @ wrench_B)
    if np.linalg.norm(outside) > 1e-9 * max(1.0, np.linalg.norm(wrench_B)):
        raise ValueError(
            f"wrench_B = {wrench_B}: not producible by {params.name} (rank {rank} allocation); the "
            f"component {outside} lies outside the range of Jbar")
    u_free = np.linalg.pinv(J, rcond=1e-9) @ wrench_B
    if not enforce_bounds or (np.all(u_free >= params.u_min) and np.all(u_free <= params.u_max)):
        return u_free
    n = params.num_rotors
    u_scale = float(np.max(params.u_max))
    prog = MathematicalProgram()
    z = prog.NewContinuousVariables(n, "u_scaled")  # u = u_scale * z keeps the problem well scaled
    A = Ur.T @ J * u_scale
    row = np.max(np.abs(A), axis=1)
    prog.AddLinearEqualityConstraint(A / row[:, None], (Ur.T @ wrench_B) / row, z)
    prog.AddBoundingBoxConstraint(params.u_min / u_scale, params.u_max / u_scale, z)
    prog.AddQuadraticCost(2.0 * np.eye(n), np.zeros(n), z, is_convex=True)
    result = ClarabelSolver().Solve(prog)
    if not result.is_success():
        bad = [i + 1 for i in range(n)
               if not params.u_min[i] <= u_free[i] <= params.u_max[i]]
        raise ValueError(
            f"wrench_B = {wrench_B}: no rotor command within [u_min, u_max] produces it for "
            f"{params.name}; the least-norm command {u_free} violates the bounds of rotor(s) {bad}")
    return u_scale * result.GetSolution(z)


def hover_command(params: MultirotorParams, rpy=(0.0, 0.0, 0.0)) -> np.ndarray:
    """u_hover: least-effort u >= u_min giving zero acceleration at attitude ``rpy`` (ZYX) and rest.

    At level attitude the wrench is [0, 0, m g, 0, 0, 0] in B; at another attitude the body force is
    R_WB^T [0, 0, m g] (full actuation needed off level).
    """
    R_WB = RollPitchYaw(*rpy).ToRotationMatrix()
    f_B = R_WB.inverse().multiply(np.array([0.0, 0.0, params.weight_N]))
    return solve_rotor_commands(params, np.concatenate([f_B, np.zeros(3)]))
