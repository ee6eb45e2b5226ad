"""Adaptive super-twisting control (ASTC) of the quadrotor, chapter 4: its regular form and the controller.

* :class:`QuadrotorRegularForm`: the dynamic extension (4.11)-(4.15) (thrust rho and its rate zeta become
  states, the new input is ubar = [zeta_dot; tau_B]), jerk from the state (4.20) and the decoupled model
  (4.17)-(4.19) ``[p''''; psi''] = a(z) + b(z) ubar``, with the singular configurations of Assumption 4.2
  refused.
* :class:`AdaptiveSuperTwistingController` (:class:`AstcParams`): sliding variables (4.24), nominal dynamic
  inversion plus the super-twisting term (4.23), integration of the dynamic extension, at the sampling
  time T_e.

The per-channel law (4.26)-(4.28) is :mod:`drake_hri.control.super_twisting`; the fully actuated
controller of chapter 6 is :mod:`drake_hri.control.astc_fully_actuated`. Both are re-exported here, so
``from drake_hri.control.astc import SuperTwistingParams, FullyActuatedAstcController`` keeps working.

Sign conventions. The library's world frame W is z-up, so the translational dynamics are (4.1),
``m p'' = -m g e3 + rho R e3 + f_ext``. The thesis' state-space form (4.6), its b(z) (4.18) and the jerk
(4.20) carry the signs of a z-down frame (g(7..9,1) = -(1/m) ..., f(9,1) = +g); here every expression is
rederived from (4.1)-(4.3) in z-up W and checked against finite differences and Drake's plant (see
docs/deviations.md, chapter 4).
"""

from __future__ import annotations

import dataclasses
import math
import typing

import numpy as np
from pydrake.systems.framework import LeafSystem

from drake_hri.control.astc_fully_actuated import (FullyActuatedAstcController,  # noqa: F401 (re-export)
                                                   FullyActuatedAstcParams, FullyActuatedRegularForm)
from drake_hri.control.super_twisting import (SuperTwistingLaw, SuperTwistingParams, check_super_twisting,  # noqa: F401
                                              super_twisting_step)
from drake_hri.params import MultirotorParams
from drake_hri.plant import STATE_SIZE
from drake_hri.so3 import PITCH_SINGULARITY_MARGIN
from drake_hri.systems_util import current_state_into, declare_published_state, kernel, lu_solve
from drake_hri.trajectories import ATTITUDE_REFERENCE_SIZE, POSITION_REFERENCE_SIZE, YAW_D, YAWDDOT_D, YAWDOT_D
from drake_hri.validation import finite_tuple, non_finite_error, rigid_body_model

# Status codes of the compiled regular form and controller tick.
_OK, _NON_FINITE, _NO_THRUST, _SINGULAR_ATTITUDE = 0, 1, 2, 3
# Layout of the regular form's model vector: [m, g, cos limit, I_B (9), I_B^-1 (9), -[e3]x I_B^-1 (9)],
# 3x3 blocks row-major.
_M_I, _M_I_INV, _M_E3X = 3, 12, 21


@kernel
def _quadrotor_form(rpy, w, rho, zeta, pddot, use_pddot, model, a, b, jerk):
    """Writes a (4), b (4x4) and the jerk (3) of :meth:`QuadrotorRegularForm.evaluate`; returns
    (status, psi_dot)."""
    m, g, cos_limit = model[0], model[1], model[2]
    I, I_inv, E3X = model[_M_I:_M_I + 9], model[_M_I_INV:_M_I_INV + 9], model[_M_E3X:_M_E3X + 9]
    cphi, sphi = math.cos(rpy[0]), math.sin(rpy[0])
    cth, sth = math.cos(rpy[1]), math.sin(rpy[1])
    if not rho > 0:
        return _NO_THRUST, 0.0
    if abs(cphi) < cos_limit or abs(cth) < cos_limit:
        return _SINGULAR_ATTITUDE, 0.0
    cy, sy = math.cos(rpy[2]), math.sin(rpy[2])
    # R_WB = Rz(psi) Ry(theta) Rx(phi) (2.2), row-major.
    R = (cy * cth, cy * sth * sphi - sy * cphi, cy * sth * cphi + sy * sphi,
         sy * cth, sy * sth * sphi + cy * cphi, sy * sth * cphi - cy * sphi,
         -sth, cth * sphi, cth * cphi)
    p, q, r = w[0], w[1], w[2]
    Iw0 = I[0] * p + I[1] * q + I[2] * r
    Iw1 = I[3] * p + I[4] * q + I[5] * r
    Iw2 = I[6] * p + I[7] * q + I[8] * r
    c0, c1, c2 = Iw1 * r - Iw2 * q, Iw2 * p - Iw0 * r, Iw0 * q - Iw1 * p  # -w x I w
    wdot0 = (I_inv[0] * c0 + I_inv[1] * c1 + I_inv[2] * c2, I_inv[3] * c0 + I_inv[4] * c1 + I_inv[5] * c2,
             I_inv[6] * c0 + I_inv[7] * c1 + I_inv[8] * c2)
    # 2 zeta (w x e3) + rho w x (w x e3) + rho (wdot0 x e3), with w x e3 = (q, -p, 0).
    v = (2.0 * zeta * q + rho * (p * r) + rho * wdot0[1], 2.0 * zeta * -p + rho * (q * r) + rho * -wdot0[0],
         rho * (-p * p - q * q))
    Re3 = (R[2], R[5], R[8])
    if use_pddot:
        per_mass = (Re3[0] * pddot[0] + Re3[1] * pddot[1] + Re3[2] * pddot[2] + g * Re3[2]) / rho
    else:
        per_mass = 1.0 / m
    for i in range(3):
        jerk[i] = (zeta * Re3[i] + rho * (R[3 * i] * q + R[3 * i + 1] * -p)) * per_mass
        a[i] = (R[3 * i] * v[0] + R[3 * i + 1] * v[1] + R[3 * i + 2] * v[2]) / m
        b[i, 0] = Re3[i] / m
        for j in range(3):
            b[i, 1 + j] = (rho / m) * (R[3 * i] * E3X[j] + R[3 * i + 1] * E3X[3 + j] + R[3 * i + 2] * E3X[6 + j])
    # Third row of T (2.9) and its time derivative along (phi_dot, theta_dot) = rows 1, 2 of T w.
    T3_1, T3_2 = sphi / cth, cphi / cth
    phi_dot = p + (q * sphi + r * cphi) * sth / cth
    theta_dot = q * cphi - r * sphi
    T3d_1 = (cphi * phi_dot * cth + sphi * sth * theta_dot) / cth ** 2
    T3d_2 = (-sphi * phi_dot * cth + cphi * sth * theta_dot) / cth ** 2
    a[3] = T3d_1 * q + T3d_2 * r + T3_1 * wdot0[1] + T3_2 * wdot0[2]
    b[3, 0] = 0.0
    for j in range(3):
        b[3, 1 + j] = T3_1 * I_inv[3 + j] + T3_2 * I_inv[6 + j]
    return _OK, T3_1 * q + T3_2 * r


@kernel
def _wrap(angle):
    """Angle wrapped into [-pi, pi) [rad]."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


# Layout of the controller's gain vector: [l1 (3), l2 (3), l3 (3), l_psi, jerk from measured pddot].
_G_L1, _G_L2, _G_L3, _G_LPSI, _G_PDDOT = 0, 3, 6, 9, 10


@kernel
def _sliding(x, pddot, ref, att, rho, zeta, model, gains, a, b, jerk, sigma, nu):
    """Writes sigma, nu (4.24), a, b and the jerk of :meth:`AdaptiveSuperTwistingController.sliding_variables`;
    returns the status of the regular form."""
    status, psi_dot = _quadrotor_form(x[3:6], x[9:12], rho, zeta, pddot, gains[_G_PDDOT] != 0.0, model, a, b, jerk)
    if status != _OK:
        return status
    for i in range(3):
        l1, l2, l3 = gains[_G_L1 + i], gains[_G_L2 + i], gains[_G_L3 + i]
        e, e1, e2, e3 = x[i] - ref[i], x[6 + i] - ref[3 + i], pddot[i] - ref[6 + i], jerk[i] - ref[9 + i]
        sigma[i] = e3 + l3 * e2 + l2 * e1 + l1 * e
        nu[i] = ref[12 + i] - l3 * e3 - l2 * e2 - l1 * e1
    e_psi = _wrap(x[5] - att[YAW_D])
    e_psi_dot = psi_dot - att[YAWDOT_D]
    sigma[3] = e_psi_dot + gains[_G_LPSI] * e_psi
    nu[3] = att[YAWDDOT_D] - gains[_G_LPSI] * e_psi_dot
    return _OK


# Layout of the controller's discrete state (one group, so the update writes it once).
_RHO = 0            # thrust rho [N]               (dynamic extension, 4.12)
_TAU = slice(1, 4)  # body torque tau_B [N m]
_ZETA = 4           # thrust rate zeta [N/s]        (4.12b)
_V = slice(5, 9)    # super-twisting integrators v (4.26)
_ALPHA = slice(9, 13)
_SIGMA = slice(13, 17)
_U_FF = slice(17, 21)
_U_SM = slice(21, 25)
_STATE_SIZE = 25


@kernel
def _astc_step(x, pddot, ref, att, s, model, gains, law, work, out):
    """One sample of the controller (class docstring) into ``out`` (the state layout); returns a status
    (``_NON_FINITE`` for a non-finite input or command). ``work`` is a (4, 10) scratch: b, a, sigma, nu, the
    two right-hand sides, the jerk. ``s`` (scratch) first receives the current state, which ``out`` holds on
    entry (:func:`~drake_hri.systems_util.current_state_into`)."""
    current_state_into(out, s)
    total = 0.0
    for i in range(12):
        total += x[i]
    for i in range(3):
        total += pddot[i]
    for i in range(15):
        total += ref[i] + att[i]
    if not math.isfinite(total):
        return _NON_FINITE
    b, a, sigma, nu, rhs, jerk = work[:, 0:4], work[:, 4], work[:, 5], work[:, 6], work[:, 7:9], work[:3, 9]
    rho, zeta = s[_RHO], s[_ZETA]
    status = _sliding(x, pddot, ref, att, rho, zeta, model, gains, a, b, jerk, sigma, nu)
    if status != _OK:
        return status
    # w into rhs[:, 1], a column like the fully actuated controller's w: one compilation of the law for both.
    super_twisting_step(sigma, s[5:9], s[9:13], law, rhs[:, 1], out[5:9], out[9:13])
    for i in range(4):
        rhs[i, 0] = nu[i] - a[i]
        out[13 + i] = sigma[i]
    lu_solve(b, rhs)  # [u_ff, u_sm] = b^-1 [nu - a, w]
    T_e = law[0]
    for i in range(4):
        out[17 + i] = rhs[i, 0]
        out[21 + i] = rhs[i, 1]
    u0 = rhs[0, 0] + rhs[0, 1]
    out[_RHO] = rho + T_e * zeta + 0.5 * T_e * T_e * u0
    for i in range(3):
        out[1 + i] = rhs[1 + i, 0] + rhs[1 + i, 1]
    out[_ZETA] = zeta + T_e * u0
    return _OK if math.isfinite(out[0] + out[1] + out[2] + out[3]) else _NON_FINITE


def _raise_for(status, rpy, rho):
    """The ValueError of a regular-form status (nothing for _OK)."""
    if status == _NO_THRUST:
        raise ValueError(f"QuadrotorRegularForm: thrust rho = {rho!r} N makes b(z) singular "
                         "(Assumption 4.2 needs rho > 0)")
    if status == _SINGULAR_ATTITUDE:
        raise ValueError(f"QuadrotorRegularForm: roll {rpy[0]!r}, pitch {rpy[1]!r} rad make b(z) singular "
                         f"(Assumption 4.2 needs both in (-pi/2, pi/2), margin {PITCH_SINGULARITY_MARGIN})")


# --------------------------------------------------------------------------------------------------
# Regular form of the dynamically extended quadrotor (4.11)-(4.20)
# --------------------------------------------------------------------------------------------------
class QuadrotorRegularForm:
    """The quadrotor's regular form: jerk (4.20) and ``[p''''; psi''] = a(z) + b(z) ubar`` (4.19), z-up W.

    With thrust rho, its rate zeta = rho' and the dynamic extension ubar = [zeta'; tau_B] (4.11)-(4.12),
    R = R_WB(rpy), e3 = [0, 0, 1], w = omega_B, wdot0 = I^-1 (-w x I w) (the torque-free part of (4.2))::

        p'''  = (zeta R e3 + rho R (w x e3)) / m                                           (4.20)
        p'''' = R (2 zeta (w x e3) + rho w x (w x e3) + rho (wdot0 x e3)) / m               a_p (4.18)
              + [R e3 / m,  -rho R [e3]x I^-1 / m] ubar                                      b_p
        psi'  = T_3(rpy) w,   psi'' = T3_dot w + T_3 wdot0 + [0, T_3 I^-1] ubar              a_psi, b_psi

    where T_3 = [0, sin(phi)/cos(theta), cos(phi)/cos(theta)] is the third row of T (2.9). b(z) is singular
    at rho = 0 and at |phi| or |theta| = pi/2 (Assumption 4.2); :meth:`evaluate` refuses those
    configurations (and any within ``so3.PITCH_SINGULARITY_MARGIN`` of +-pi/2) with a ValueError.

    Args:
        mass_kg: m [kg] of the model (the controller's, possibly wrong, value), > 0.
        inertia_matrix: I_B [kg m^2] (3x3, symmetric positive definite) of the model.
        gravity_mps2: g [m/s^2], > 0.
    """

    def __init__(self, mass_kg: float, inertia_matrix, gravity_mps2: float):
        self.mass_kg, self.inertia_matrix, self.gravity_mps2 = rigid_body_model(
            "QuadrotorRegularForm", mass_kg, inertia_matrix, gravity_mps2)
        I_inv = np.linalg.inv(self.inertia_matrix)
        e3x = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
        #: The numbers the compiled form reads: [m, g, cos of the singularity margin, I_B, I_B^-1,
        #: -[e3]x I_B^-1 (the body torque's effect on wdot x e3)], 3x3 blocks row-major.
        self.model = np.concatenate([[self.mass_kg, self.gravity_mps2, math.sin(PITCH_SINGULARITY_MARGIN)],
                                     self.inertia_matrix.reshape(9), I_inv.reshape(9), (-e3x @ I_inv).reshape(9)])

    @classmethod
    def from_params(cls, params: MultirotorParams) -> "QuadrotorRegularForm":
        return cls(params.mass_kg, params.inertia_matrix, params.gravity_mps2)

    def evaluate(self, rpy, w_B, rho: float, zeta: float, pddot_W=None):
        """``(a (4), b (4x4), jerk (3), psi_dot)`` at attitude rpy (ZYX) [rad], omega_B [rad/s] (in B),
        thrust rho [N] and its rate zeta [N/s]; a in [m/s^4 x3, rad/s^2], b maps [N/s, N m x3] to them,
        jerk p''' in W [m/s^3], psi_dot [rad/s].

        With a measured acceleration ``pddot_W`` [m/s^2, W], the jerk (4.20) uses the thrust per unit mass
        it implies, ``rho / m = z_B . (p'' + g e3)`` (4.1), instead of rho / m_model: exact without external
        force (a force f biases it by f . z_B / m), and free of the model's mass error, which otherwise
        scales the jerk and so the sliding variable. a(z) and b(z) always use the model's m and I_B."""
        rpy = np.asarray(rpy, dtype=float)
        a, b, jerk = np.empty(4), np.empty((4, 4)), np.empty(3)
        pddot = np.zeros(3) if pddot_W is None else np.asarray(pddot_W, dtype=float)
        status, psi_dot = _quadrotor_form(rpy, np.asarray(w_B, dtype=float), float(rho), float(zeta), pddot,
                                          pddot_W is not None, self.model, a, b, jerk)
        _raise_for(status, rpy, rho)
        return a, b, jerk, psi_dot


# --------------------------------------------------------------------------------------------------
# Controller parameters and system
# --------------------------------------------------------------------------------------------------
def _check_hurwitz(name: str, coefficients) -> None:
    """Raises unless s^n + c_{n-1} s^{n-1} + ... + c_0 (coefficients ascending) has roots in Re < 0."""
    roots = np.roots(np.concatenate([[1.0], coefficients[::-1]]))
    if not np.all(roots.real < 0):
        raise ValueError(f"{name} = {tuple(coefficients)!r}: the sliding surface polynomial has roots "
                         f"{np.round(roots, 4).tolist()}; all must have negative real part (Hurwitz: "
                         "for s^3 + l3 s^2 + l2 s + l1 that is l1 > 0, l3 > 0, l2 l3 > l1)")


@dataclasses.dataclass(frozen=True)
class AstcParams:
    """Parameters of :class:`AdaptiveSuperTwistingController` (table 4.1 by default).

    The sliding variables (4.24) are sigma_k = e_k''' + l3_k e_k'' + l2_k e_k' + l1_k e_k for the
    positions k = x, y, z and sigma_psi = e_psi' + l_psi e_psi.

    Args:
        lambda_1: position error gains (l1_x, l1_y, l1_z) (table 4.1: 15, 15, 15).
        lambda_2: velocity error gains (11, 11, 11).
        lambda_3: acceleration error gains (6, 6, 6).
        lambda_yaw: yaw error gain l_psi, > 0 (1).
        super_twisting: the 4-channel law (x, y, z, psi): :class:`SuperTwistingParams`; its
            sampling_time_s is the controller's T_e.
        jerk_from_measured_acceleration: True (default): the jerk (4.20) takes rho / m from the measured
            acceleration (fig 4.1: "jerk ... calculated from acceleration"), so a wrong model mass does
            not bias the sliding variable; False: rho / m_model, literally (4.20) (see
            :meth:`QuadrotorRegularForm.evaluate` and docs/deviations.md).

    Each s^3 + l3 s^2 + l2 s + l1 must be Hurwitz (ValueError otherwise).
    """

    lambda_1: typing.Tuple[float, float, float] = (15.0, 15.0, 15.0)
    lambda_2: typing.Tuple[float, float, float] = (11.0, 11.0, 11.0)
    lambda_3: typing.Tuple[float, float, float] = (6.0, 6.0, 6.0)
    lambda_yaw: float = 1.0
    super_twisting: SuperTwistingParams = dataclasses.field(default_factory=SuperTwistingParams)
    jerk_from_measured_acceleration: bool = True

    def __post_init__(self):
        for name in ("lambda_1", "lambda_2", "lambda_3"):
            object.__setattr__(self, name, finite_tuple(f"AstcParams.{name}", getattr(self, name), 3))
        for k, axis in enumerate("xyz"):
            _check_hurwitz(f"AstcParams (lambda_1, lambda_2, lambda_3)[{axis}]",
                           np.array([self.lambda_1[k], self.lambda_2[k], self.lambda_3[k]]))
        if not (math.isfinite(self.lambda_yaw) and self.lambda_yaw > 0):
            raise ValueError(f"AstcParams.lambda_yaw = {self.lambda_yaw!r}: must be > 0 (Hurwitz "
                             "s + lambda_yaw)")
        check_super_twisting("AstcParams", self.super_twisting, "x, y, z, psi")

    @property
    def sampling_time_s(self) -> float:
        return self.super_twisting.sampling_time_s

    @classmethod
    def standard_stc(cls, alpha=(20.0, 20.0, 20.0, 2.0), **kwargs) -> "AstcParams":
        """The standard STC of sec 4.4.3: same surfaces, adaptation off, fixed alpha."""
        return cls(super_twisting=SuperTwistingParams.standard_stc(alpha), **kwargs)


class AdaptiveSuperTwistingController(LeafSystem):
    """Adaptive super-twisting tracking controller of a quadrotor (4.23)-(4.28), at T_e.

    .. pydrake_system::

        name: AdaptiveSuperTwistingController
        input_ports:
        - x_measured
        - pddot_measured_W
        - position_reference
        - attitude_reference
        - saturation
        output_ports:
        - wrench_cmd
        - sigma
        - alpha
        - u_ff
        - u_sm
        - published_state

    Inputs:

    * ``x_measured`` (12): thesis state (4.5) ``[p_W (m), rpy (rad, ZYX), pdot_W (m/s), omega_B (rad/s, B)]``.
    * ``pddot_measured_W`` (3): measured acceleration p'' in W [m/s^2] (sec 4.4.1: the controller gets p,
      p', p'' and omega_B).
    * ``position_reference`` (15): ``[p_d, p_d', p_d'', p_d''', p_d'''']`` in W (m, s), continuous to snap.
    * ``attitude_reference`` (15): the trajectories layout; only psi_d, psi_d', psi_d'' are used.
    * ``saturation`` (n rotors, only with ``super_twisting.freeze_on_saturation``): the allocation's flags of
      the flown command; at a tick with any flag set alpha holds (:class:`SuperTwistingLaw`).

    Every T_e, with e = p - p_d, the jerk p''' of (4.20) from (rho, zeta, omega_B) (and, by default, rho / m
    from the measured p'') and e_psi wrapped into [-pi, pi)::

        sigma = [e''' + l3 e'' + l2 e' + l1 e (x, y, z);  e_psi' + l_psi e_psi]                 (4.24)
        nu    = [p_d'''' - l3 e''' - l2 e'' - l1 e';  psi_d'' - l_psi e_psi']
        u_ff  = b(z)^-1 (nu - a(z))        nominal dynamic inversion (sigma' = 0 for the model)
        u_sm  = b(z)^-1 w,   w from SuperTwistingLaw(sigma)                                   (4.26)-(4.28)
        ubar  = u_ff + u_sm = [zeta'; tau_B]                                                   (4.23)

    and the dynamic extension is integrated exactly over one sample of constant zeta' (4.12):
    ``rho += T_e zeta + T_e^2 / 2 zeta'``, ``zeta += T_e zeta'``.

    Outputs (all copies of the discrete state, no direct feedthrough; held between samples):

    * ``wrench_cmd`` (4): ``[rho (N, along z_B); tau_B (N m, B)]``, for a :class:`RotorAllocation`.
    * ``sigma`` (4): sliding variables [m/s^3 x3, rad/s]. ``alpha`` (4): super-twisting gains.
    * ``u_ff`` (4), ``u_sm`` (4): the two terms of ubar, ``[zeta' (N/s); tau_B (N m)]``.

    rho starts at the model's weight m g (hover), zeta, v at 0, alpha at ``alpha_initial``. A state where
    b(z) is singular (rho <= 0, roll or pitch at +-pi/2) stops the simulation with a ValueError
    (:class:`QuadrotorRegularForm`).

    Args:
        model: the controller's vehicle model (mass, inertia, gravity); the plant may differ (4.22).
        params: :class:`AstcParams` (table 4.1 by default; :meth:`AstcParams.standard_stc` for the STC).
    """

    def __init__(self, model: MultirotorParams, params: AstcParams = None):
        super().__init__()
        params = params or AstcParams()
        self.params = params
        self.model = model
        self.regular_form = QuadrotorRegularForm.from_params(model)
        self.law = SuperTwistingLaw(params.super_twisting)
        self.sampling_time_s = params.sampling_time_s
        self._gains = np.concatenate([params.lambda_1, params.lambda_2, params.lambda_3, [params.lambda_yaw],
                                      [float(params.jerk_from_measured_acceleration)]])
        self._work = np.zeros((4, 10))
        self._old_state = np.empty(_STATE_SIZE)  # _astc_step's

        self.x_measured_input = self.DeclareVectorInputPort("x_measured", STATE_SIZE)
        self.pddot_input = self.DeclareVectorInputPort("pddot_measured_W", 3)
        self.position_reference_input = self.DeclareVectorInputPort(
            "position_reference", POSITION_REFERENCE_SIZE)
        self.attitude_reference_input = self.DeclareVectorInputPort(
            "attitude_reference", ATTITUDE_REFERENCE_SIZE)
        self.saturation_input = self.law.declare_saturation_input(self, model.num_rotors)

        initial = np.zeros(_STATE_SIZE)
        initial[_RHO] = model.weight_N
        initial[_ALPHA] = self.law.initial_alpha()
        self._state_index, ports = declare_published_state(
            self, initial, self.sampling_time_s, self._update,
            wrench_cmd=slice(0, 4), sigma=_SIGMA, alpha=_ALPHA, u_ff=_U_FF, u_sm=_U_SM)
        (self.wrench_cmd_output, self.sigma_output, self.alpha_output, self.u_ff_output,
         self.u_sm_output) = ports

    def set_initial_thrust(self, context, rho_N: float, zeta_Nps: float = 0.0) -> None:
        """Sets rho and zeta of the dynamic extension in this system's context."""
        state = context.get_mutable_discrete_state(self._state_index)
        state.SetAtIndex(_RHO, rho_N)
        state.SetAtIndex(_ZETA, zeta_Nps)

    def sliding_variables(self, x, pddot, position_reference, attitude_reference, rho, zeta):
        """``(sigma (4), nu (4), a (4), b (4x4))`` of (4.24), (4.19) at one sample (see the class doc)."""
        x = np.asarray(x, dtype=float)
        sigma, nu, a, b, jerk = np.empty(4), np.empty(4), np.empty(4), np.empty((4, 4)), np.empty(3)
        status = _sliding(x, np.asarray(pddot, dtype=float), np.asarray(position_reference, dtype=float),
                          np.asarray(attitude_reference, dtype=float), float(rho), float(zeta),
                          self.regular_form.model, self._gains, a, b, jerk, sigma, nu)
        _raise_for(status, x[3:6], rho)
        return sigma, nu, a, b

    def _update(self, context, discrete_state):
        x = self.x_measured_input.Eval(context)
        pddot = self.pddot_input.Eval(context)
        ref = self.position_reference_input.Eval(context)
        att = self.attitude_reference_input.Eval(context)
        s = self._old_state  # the current state, once _astc_step has read it
        status = _astc_step(x, pddot, ref, att, s, self.regular_form.model, self._gains,
                            self.law.tick_coefficients(self.saturation_input, context), self._work,
                            discrete_state.get_mutable_value(self._state_index))
        if status == _NON_FINITE:
            raise non_finite_error("AdaptiveSuperTwistingController", context.get_time(), x_measured=x,
                                   pddot_measured_W=pddot, position_reference=ref, attitude_reference=att)
        if status != _OK:
            _raise_for(status, x[3:6], s[_RHO])


def wrap_angle(angle):
    """Angle(s) wrapped into [-pi, pi) [rad]."""
    return (np.asarray(angle) + np.pi) % (2.0 * np.pi) - np.pi
