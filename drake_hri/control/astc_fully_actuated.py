"""Adaptive super-twisting control of a fully actuated multirotor, chapter 6 (6.17)-(6.35).

* :class:`FullyActuatedRegularForm`: the regular form (6.17)-(6.24) in the body wrench (every output of
  relative degree 2), and its body-rate variant the controller uses.
* :class:`FullyActuatedAstcController` (:class:`FullyActuatedAstcParams`): sliding variables (6.30),
  nominal inversion plus the super-twisting term (6.32)-(6.35), at T_e. The per-channel law is chapter 4's
  (:mod:`drake_hri.control.super_twisting`).
"""

from __future__ import annotations

import dataclasses
import math
import typing

import numpy as np
from pydrake.systems.framework import LeafSystem

from drake_hri.control.super_twisting import (SuperTwistingLaw, SuperTwistingParams, check_super_twisting,
                                              super_twisting_step)
from drake_hri.geometry import allocation_properties
from drake_hri.params import MultirotorParams
from drake_hri.plant import STATE_SIZE
from drake_hri.so3 import PITCH_SINGULARITY_MARGIN, rotation_zyx_into
from drake_hri.systems_util import current_state_into, declare_published_state, kernel
from drake_hri.trajectories import ATTITUDE_REFERENCE_SIZE, POSITION_REFERENCE_SIZE
from drake_hri.validation import all_positive, finite_tuple, non_finite_error, rigid_body_model

# Layout of the regular form's model vector: [m, g, I_B (9), I_B^-1 (9)], 3x3 blocks row-major.
_M_I, _M_I_INV = 2, 11


@kernel
def _body_rate_form(rpy, w, model, a, R):
    """Writes a (6) of ``[p''; w'] = a + b Lambda`` and R_WB (3x3); b = diag(R / m, I_B^-1)."""
    I, I_inv = model[_M_I:_M_I + 9], model[_M_I_INV:_M_I_INV + 9]
    rotation_zyx_into(rpy, R)
    Iw0 = I[0] * w[0] + I[1] * w[1] + I[2] * w[2]
    Iw1 = I[3] * w[0] + I[4] * w[1] + I[5] * w[2]
    Iw2 = I[6] * w[0] + I[7] * w[1] + I[8] * w[2]
    c = (w[1] * Iw2 - w[2] * Iw1, w[2] * Iw0 - w[0] * Iw2, w[0] * Iw1 - w[1] * Iw0)  # w x I w
    a[0], a[1], a[2] = 0.0, 0.0, -model[1]
    for i in range(3):
        a[3 + i] = -(I_inv[3 * i] * c[0] + I_inv[3 * i + 1] * c[1] + I_inv[3 * i + 2] * c[2])


@kernel
def _sliding(x, ref, att, model, gains, work):
    """Writes into ``work`` (6, 13) the columns a, sigma, nu (6.30) (see the controller's docstring) and
    the 3x3 blocks R_WB (columns 4-6), R_a (7-9) and R^T R_a (10-12)."""
    a, sigma, nu = work[:, 0], work[:, 1], work[:, 2]
    R, R_a, Q = work[:3, 4:7], work[:3, 7:10], work[:3, 10:13]
    _body_rate_form(x[3:6], x[9:12], model, a, R)
    rotation_zyx_into(att[0:3], R_a)
    for i in range(3):
        for j in range(3):
            Q[i, j] = R[0, i] * R_a[0, j] + R[1, i] * R_a[1, j] + R[2, i] * R_a[2, j]
    e_R = (0.5 * (Q[1, 2] - Q[2, 1]), 0.5 * (Q[2, 0] - Q[0, 2]), 0.5 * (Q[0, 1] - Q[1, 0]))  # (6.28)
    w = (x[9], x[10], x[11])
    w_a = (Q[0, 0] * att[9] + Q[0, 1] * att[10] + Q[0, 2] * att[11],
           Q[1, 0] * att[9] + Q[1, 1] * att[10] + Q[1, 2] * att[11],
           Q[2, 0] * att[9] + Q[2, 1] * att[10] + Q[2, 2] * att[11])  # R^T R_a w_a, in B
    e_w = (w[0] - w_a[0], w[1] - w_a[1], w[2] - w_a[2])  # (6.29)
    cross = (w[1] * w_a[2] - w[2] * w_a[1], w[2] * w_a[0] - w[0] * w_a[2], w[0] * w_a[1] - w[1] * w_a[0])
    trace = Q[0, 0] + Q[1, 1] + Q[2, 2]
    for i in range(3):
        l_p, l_R = gains[i], gains[3 + i]
        e_p, e_v = x[i] - ref[i], x[6 + i] - ref[3 + i]
        sigma[i] = e_v + l_p * e_p
        sigma[3 + i] = e_w[i] + l_R * e_R[i]
        nu[i] = ref[6 + i] - l_p * e_v
        # E = 1/2 (tr(R^T R_a) I - R^T R_a), so that e_R' = E e_w.
        E_e_w = (0.5 * ((trace if i == 0 else 0.0) - Q[i, 0]) * e_w[0]
                 + 0.5 * ((trace if i == 1 else 0.0) - Q[i, 1]) * e_w[1]
                 + 0.5 * ((trace if i == 2 else 0.0) - Q[i, 2]) * e_w[2])
        nu[3 + i] = (-cross[i] + (Q[i, 0] * att[12] + Q[i, 1] * att[13] + Q[i, 2] * att[14])
                     - l_R * E_e_w)


@kernel
def _fa_step(x, ref, att, s, model, gains, law, work, out):
    """One sample of the controller into ``out`` (the state layout); False when an input has a non-finite
    entry (writing nothing) or the wrench command came out non-finite. ``s`` (scratch) first receives the
    current state, which ``out`` holds on entry (:func:`~drake_hri.systems_util.current_state_into`)."""
    current_state_into(out, s)
    total = 0.0
    for i in range(12):
        total += x[i]
    for i in range(15):
        total += ref[i] + att[i]
    if not math.isfinite(total):
        return False
    _sliding(x, ref, att, model, gains, work)
    a, sigma, nu, w, R = work[:, 0], work[:, 1], work[:, 2], work[:, 3], work[:3, 4:7]
    super_twisting_step(sigma, s[6:12], s[12:18], law, w, out[6:12], out[12:18])
    # b = diag(R / m, I^-1): its inverse is diag(m R^T, I).
    m, I = model[0], model[_M_I:_M_I + 9]
    for i in range(3):
        ff_f = ((m * m) * (R[0, i] / m) * (nu[0] - a[0]) + (m * m) * (R[1, i] / m) * (nu[1] - a[1])
                + (m * m) * (R[2, i] / m) * (nu[2] - a[2]))
        sm_f = (m * m) * (R[0, i] / m) * w[0] + (m * m) * (R[1, i] / m) * w[1] + (m * m) * (R[2, i] / m) * w[2]
        ff_t = I[3 * i] * (nu[3] - a[3]) + I[3 * i + 1] * (nu[4] - a[4]) + I[3 * i + 2] * (nu[5] - a[5])
        sm_t = I[3 * i] * w[3] + I[3 * i + 1] * w[4] + I[3 * i + 2] * w[5]
        out[24 + i], out[27 + i], out[30 + i], out[33 + i] = ff_f, ff_t, sm_f, sm_t
        out[i], out[3 + i] = ff_f + sm_f, ff_t + sm_t
    total = 0.0
    for i in range(6):
        out[18 + i] = sigma[i]
        total += out[i]
    return math.isfinite(total)


class FullyActuatedRegularForm:
    """Regular form (6.17)-(6.24) of a fully actuated multirotor, in the body wrench Lambda = [f_B; tau_B].

    Every output has relative degree 2 (6.21)-(6.24). With R = R_WB(Theta), w = omega_B, T(Theta) the
    Euler-rate matrix (2.9) (Theta' = T w) and wdot0 = -I^-1 (w x I w)::

        p''     = -g e3 + R f_B / m                          a_p = -g e3,          b_p = [R / m, 0]
        w'      = wdot0 + I^-1 tau_B                         a_w = wdot0,          b_w = [0, I^-1]
        Theta'' = T' w + T w'                                a_Theta = T' w + T wdot0,  b_Theta = [0, T I^-1]

    The thesis writes b(z) = J = diag(R / m, I^-1) [F; H] on the rotor commands u (6.7), (6.23); here the
    constant allocation [F; H] = Jbar is left to :class:`RotorAllocation`, so b(z) acts on the wrench
    (the same law: u = Jbar^-1 Lambda). Theta' uses the correct second row of T, ``q cos(phi) - r sin(phi)``
    (the printed f(5,1) of (6.19) has ``r cos(phi)``, a misprint: docs/deviations.md). b is singular only where T is, at
    |theta| = pi/2 (Assumption 6.2); :meth:`evaluate` refuses pitches within
    ``so3.PITCH_SINGULARITY_MARGIN`` of it with a ValueError.

    Args:
        mass_kg: m [kg] of the model, > 0.
        inertia_matrix: I_B [kg m^2] (3x3, symmetric positive definite) of the model.
        gravity_mps2: g [m/s^2], > 0.
    """

    def __init__(self, mass_kg: float, inertia_matrix, gravity_mps2: float):
        self.mass_kg, self.inertia_matrix, self.gravity_mps2 = rigid_body_model(
            "FullyActuatedRegularForm", mass_kg, inertia_matrix, gravity_mps2)
        self._I_inv = np.linalg.inv(self.inertia_matrix)
        #: The numbers the compiled form reads: [m, g, I_B, I_B^-1], 3x3 blocks row-major.
        self.model = np.concatenate([[self.mass_kg, self.gravity_mps2], self.inertia_matrix.reshape(9),
                                     self._I_inv.reshape(9)])
        self._cos_limit = math.sin(PITCH_SINGULARITY_MARGIN)

    @classmethod
    def from_params(cls, params: MultirotorParams) -> "FullyActuatedRegularForm":
        return cls(params.mass_kg, params.inertia_matrix, params.gravity_mps2)

    def body_rate_form(self, rpy, w_B):
        """``(a (6), b (6x6), R_WB)`` of ``[p''; w'] = a + b Lambda`` (m/s^2 in W, rad/s^2 in B)."""
        a, R = np.empty(6), np.empty((3, 3))
        _body_rate_form(np.asarray(rpy, dtype=float), np.asarray(w_B, dtype=float), self.model, a, R)
        b = np.zeros((6, 6))
        b[:3, :3] = R / self.mass_kg
        b[3:, 3:] = self._I_inv
        return a, b, R

    def evaluate(self, rpy, w_B):
        """``(a (6), b (6x6))`` of (6.24), ``[p''; Theta''] = a(z) + b(z) Lambda``, at rpy (ZYX) [rad] and
        omega_B [rad/s]; a in [m/s^2 (W) x3, rad/s^2 x3], b maps [N (B), N m (B)] to them."""
        phi, theta = float(rpy[0]), float(rpy[1])
        cphi, sphi = math.cos(phi), math.sin(phi)
        cth, sth = math.cos(theta), math.sin(theta)
        if abs(cth) < self._cos_limit:
            raise ValueError(f"FullyActuatedRegularForm: pitch {theta!r} rad makes b(z) singular "
                             f"(Assumption 6.2 needs it in (-pi/2, pi/2), margin {PITCH_SINGULARITY_MARGIN})")
        a_w, b_w, _ = self.body_rate_form(rpy, w_B)
        p, q, r = w_B
        T = np.array([[1.0, sphi * sth / cth, cphi * sth / cth],
                      [0.0, cphi, -sphi],
                      [0.0, sphi / cth, cphi / cth]])
        phi_dot, theta_dot = T[0] @ w_B, T[1] @ w_B
        # dT/dt along (phi_dot, theta_dot).
        T_dot = np.array([
            [0.0, (cphi * sth * phi_dot * cth + sphi * theta_dot) / cth ** 2,
             (-sphi * sth * phi_dot * cth + cphi * theta_dot) / cth ** 2],
            [0.0, -sphi * phi_dot, -cphi * phi_dot],
            [0.0, (cphi * phi_dot * cth + sphi * sth * theta_dot) / cth ** 2,
             (-sphi * phi_dot * cth + cphi * sth * theta_dot) / cth ** 2]])
        a = a_w.copy()
        a[3:] = T_dot @ w_B + T @ a_w[3:]
        b = b_w.copy()
        b[3:, 3:] = T @ self._I_inv
        return a, b


def _table_6_1_super_twisting() -> SuperTwistingParams:
    return SuperTwistingParams(
        sampling_time_s=1e-3, omega_alpha=(200.0 * 100,) * 3 + (20.0 * 100,) * 3, gamma=(0.8,) * 6, eta=(0.1,) * 6,
        epsilon=(1.0,) * 6, alpha_min=0.1, alpha_initial=(1.0,) * 6, u_m=(20.0,) * 3 + (50.0,) * 3)


@dataclasses.dataclass(frozen=True)
class FullyActuatedAstcParams:
    """Parameters of :class:`FullyActuatedAstcController` (table 6.1).

    Args:
        lambda_position: (l_x1, l_y1, l_z1) of (6.30) [1/s], > 0 (table 6.1: 15, 15, 15).
        lambda_orientation: (l_phi1, l_theta1, l_psi1) of (6.30) [1/s], > 0 (8, 8, 8).
        super_twisting: the 6-channel law (x, y, z, then the body axes of e_R): :class:`SuperTwistingParams`
            in virtual-control units (m/s^2, rad/s^2); its sampling_time_s is T_e. The default takes
            table 6.1's gamma, alpha_m, eta, epsilon, T_e = 1 ms and omega_alpha as printed,
            [200, 200, 200] * 100 for the positions and [20, 20, 20] * 100 for the orientation (without
            the factor 100 alpha grows too slowly to hold the 0.1-0.2 N m torque steps of sec 6.4.1 on
            the 0.011 kg m^2 inertia: 0.54 rad of attitude error instead of 0.014). u_m (20 m/s^2,
            50 rad/s^2) and alpha(0) = 1 are not printed.
    """

    lambda_position: typing.Tuple[float, float, float] = (15.0, 15.0, 15.0)
    lambda_orientation: typing.Tuple[float, float, float] = (8.0, 8.0, 8.0)
    super_twisting: SuperTwistingParams = dataclasses.field(default_factory=_table_6_1_super_twisting)

    def __post_init__(self):
        for name in ("lambda_position", "lambda_orientation"):
            values = finite_tuple(f"FullyActuatedAstcParams.{name}", getattr(self, name), 3)
            all_positive(f"FullyActuatedAstcParams.{name}", values)
            object.__setattr__(self, name, values)
        check_super_twisting("FullyActuatedAstcParams", self.super_twisting, "x, y, z, roll, pitch, yaw")

    @property
    def sampling_time_s(self) -> float:
        return self.super_twisting.sampling_time_s


# Layout of the fully actuated controller's discrete state.
_FA_WRENCH = slice(0, 6)
_FA_V = slice(6, 12)
_FA_ALPHA = slice(12, 18)
_FA_SIGMA = slice(18, 24)
_FA_U_FF = slice(24, 30)
_FA_U_SM = slice(30, 36)
_FA_STATE_SIZE = 36


class FullyActuatedAstcController(LeafSystem):
    """Adaptive super-twisting 6-DoF tracking controller of a fully actuated multirotor (6.27)-(6.35), at T_e.

    .. pydrake_system::

        name: FullyActuatedAstcController
        input_ports:
        - x_measured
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

    * ``x_measured`` (12): thesis state ``[p_W (m), rpy (rad, ZYX), pdot_W (m/s), omega_B (rad/s, B)]``.
    * ``position_reference`` (15): ``[p_a, p_a', p_a'', ...]`` in W (m, s); p_a, p_a', p_a'' are used
      (relative degree 2: no jerk, no acceleration measurement).
    * ``attitude_reference`` (15): the trajectories layout; R_a = R(rpy_a), w_a and w_a' (in the reference
      frame A) are used.
    * ``saturation`` (n rotors, only with ``super_twisting.freeze_on_saturation``): the allocation's flags of
      the flown command; at a tick with any flag set alpha holds (:class:`SuperTwistingLaw`).

    Every T_e, with e_p = p - p_a, e_R = 1/2 vee(R_a^T R - R^T R_a) (6.28), e_w = w - R^T R_a w_a (6.29)::

        sigma  = [e_p' + l_p e_p;  e_w + l_R e_R]                                              (6.30)
        nu     = [p_a'' - l_p e_p';  -w x (R^T R_a w_a) + R^T R_a w_a' - l_R E(R, R_a) e_w]
                 with E = 1/2 (tr(R^T R_a) I - R^T R_a), so that e_R' = E e_w
        u_ff   = b^-1 (nu - a)            nominal inversion, sigma' = 0 for the model           (6.35)
        u_sm   = b^-1 w,  w = SuperTwistingLaw(sigma)                                           (6.32)-(6.34)
        Lambda = u_ff + u_sm = [f_B; tau_B]                                                     (6.27)

    where ``[p''; w'] = a + b Lambda`` is :meth:`FullyActuatedRegularForm.body_rate_form`. The orientation
    channels are written in body rates because (6.30) uses e_w, whose derivative is w' (not Theta''); the
    Euler form (6.24) is :meth:`FullyActuatedRegularForm.evaluate`. The two forms have the same b up to
    the invertible T(Theta), so the law is the same away from |pitch| = pi/2.

    Outputs (copies of the discrete state, no direct feedthrough; held between samples):

    * ``wrench_cmd`` (6): ``[f_B (N); tau_B (N m)]`` in B, for a fully actuated :class:`RotorAllocation`.
    * ``sigma`` (6): sliding variables [m/s x3, rad/s x3]. ``alpha`` (6): super-twisting gains.
    * ``u_ff`` (6), ``u_sm`` (6): the two terms of Lambda [N, N m].

    The wrench starts at hover (f_B = m g e3 at zero attitude), v at 0, alpha at ``alpha_initial``.

    Args:
        model: the controller's vehicle model (mass, inertia, gravity); the plant may differ (6.26).
        params: :class:`FullyActuatedAstcParams` (table 6.1 by default).
    """

    def __init__(self, model: MultirotorParams, params: FullyActuatedAstcParams = None):
        super().__init__()
        params = params or FullyActuatedAstcParams()
        if not isinstance(params, FullyActuatedAstcParams):
            raise ValueError(f"FullyActuatedAstcController params = {params!r}: must be "
                             "FullyActuatedAstcParams")
        rank = allocation_properties(model).rank
        if rank < 6:
            raise ValueError(
                f"FullyActuatedAstcController: vehicle {model.name!r} has an allocation matrix Jbar of rank "
                f"{rank}; the controller commands all six body-wrench components, so it needs rank 6 (a fully "
                "actuated vehicle: tilted rotors, e.g. MultirotorParams.with_tilts). A vehicle with parallel "
                "rotors takes AdaptiveSuperTwistingController")
        self.params = params
        self.model = model
        self.regular_form = FullyActuatedRegularForm.from_params(model)
        self.law = SuperTwistingLaw(params.super_twisting)
        self.sampling_time_s = params.sampling_time_s
        self._gains = np.concatenate([params.lambda_position, params.lambda_orientation])
        self._work = np.zeros((6, 13))
        self._old_state = np.empty(_FA_STATE_SIZE)  # _fa_step's

        self.x_measured_input = self.DeclareVectorInputPort("x_measured", STATE_SIZE)
        self.position_reference_input = self.DeclareVectorInputPort(
            "position_reference", POSITION_REFERENCE_SIZE)
        self.attitude_reference_input = self.DeclareVectorInputPort(
            "attitude_reference", ATTITUDE_REFERENCE_SIZE)
        self.saturation_input = self.law.declare_saturation_input(self, model.num_rotors)

        initial = np.zeros(_FA_STATE_SIZE)
        initial[2] = model.weight_N
        initial[_FA_ALPHA] = self.law.initial_alpha()
        self._state_index, ports = declare_published_state(
            self, initial, self.sampling_time_s, self._update,
            wrench_cmd=_FA_WRENCH, sigma=_FA_SIGMA, alpha=_FA_ALPHA, u_ff=_FA_U_FF, u_sm=_FA_U_SM)
        (self.wrench_cmd_output, self.sigma_output, self.alpha_output, self.u_ff_output,
         self.u_sm_output) = ports

    def sliding_variables(self, x, position_reference, attitude_reference):
        """``(sigma (6), nu (6), a (6), b (6x6))`` of (6.30) at one sample (see the class doc)."""
        x = np.asarray(x, dtype=float)
        if not np.all(np.isfinite(x)):
            raise ValueError(f"FullyActuatedAstcController.x_measured = {x}: non-finite entry")
        work = np.zeros((6, 13))
        _sliding(x, np.asarray(position_reference, dtype=float), np.asarray(attitude_reference, dtype=float),
                 self.regular_form.model, self._gains, work)
        b = np.zeros((6, 6))
        b[:3, :3] = work[:3, 4:7] / self.regular_form.mass_kg
        b[3:, 3:] = self.regular_form._I_inv
        return work[:, 1].copy(), work[:, 2].copy(), work[:, 0].copy(), b

    def _update(self, context, discrete_state):
        x = self.x_measured_input.Eval(context)
        ref = self.position_reference_input.Eval(context)
        att = self.attitude_reference_input.Eval(context)
        if not _fa_step(x, ref, att, self._old_state,
                        self.regular_form.model, self._gains,
                        self.law.tick_coefficients(self.saturation_input, context), self._work,
                        discrete_state.get_mutable_value(self._state_index)):
            raise non_finite_error("FullyActuatedAstcController", context.get_time(), x_measured=x,
                                   position_reference=ref, attitude_reference=att)
