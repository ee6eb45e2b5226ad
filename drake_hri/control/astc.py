"""Adaptive super-twisting control (ASTC) of chapter 4: the quadrotor's regular form, the per-channel
super-twisting law with gain adaptation, the controller system, and the acceleration measurement it needs.

Three layers, so that chapter 6 (fully actuated hexarotor, six relative-degree-2 outputs) reuses the law:

* :class:`SuperTwistingParams` / :class:`SuperTwistingLaw`: the per-channel super-twisting law (4.26) with
  its bound u_m, the gain adaptation (4.27), beta = 2 epsilon alpha, and the boundary layer
  mu = 4 alpha T_e (4.28), in the *virtual-control* space of each output (units of the output's r-th time
  derivative). Vectorised over any number of channels; knows nothing about quadrotors.
* :class:`QuadrotorRegularForm`: the dynamic extension (4.11)-(4.15) (thrust rho and its rate zeta become
  states, the new input is ubar = [zeta_dot; tau_B]), jerk from the state (4.20) and the decoupled model
  (4.17)-(4.19) ``[p''''; psi''] = a(z) + b(z) ubar``, with the singular configurations of Assumption 4.2
  refused.
* :class:`AdaptiveSuperTwistingController`: sliding variables (4.24), nominal dynamic inversion plus the
  super-twisting term (4.23), integration of the dynamic extension, at the sampling time T_e.

Sign conventions. The library's world frame W is z-up (DESIGN.md), so the translational dynamics are
(4.1), ``m p'' = -m g e3 + rho R e3 + f_ext``. The thesis' state-space form (4.6), its b(z) (4.18) and the
jerk (4.20) carry the signs of a z-down frame (g(7..9,1) = -(1/m) ..., f(9,1) = +g); here every expression
is rederived from (4.1)-(4.3) in z-up W and checked against finite differences and Drake's plant (see
docs/deviations.md, chapter 4).
"""

from __future__ import annotations

import dataclasses
import math
import typing

import numpy as np
from pydrake.math import RollPitchYaw
from pydrake.systems.framework import BasicVector, LeafSystem

from drake_hri.params import MultirotorParams
from drake_hri.plant import P_W, RPY, STATE_SIZE, V_W, W_B
from drake_hri.so3 import PITCH_SINGULARITY_MARGIN
from drake_hri.trajectories import (ATTITUDE_REFERENCE_SIZE, P3_D, P4_D, P_D, PDDOT_D, PDOT_D,
                                    POSITION_REFERENCE_SIZE, YAW_D, YAWDDOT_D, YAWDOT_D)


def _tuple_of(name: str, value, size=None) -> tuple:
    values = tuple(float(v) for v in value)
    if size is not None and len(values) != size:
        raise ValueError(f"{name} = {value!r}: needs {size} entries")
    if not all(math.isfinite(v) for v in values):
        raise ValueError(f"{name} = {value!r}: every entry must be finite")
    return values


def _all_positive(name: str, values: tuple) -> None:
    if not all(v > 0 for v in values):
        raise ValueError(f"{name} = {values!r}: every entry must be > 0")


# --------------------------------------------------------------------------------------------------
# Per-channel super-twisting law with gain adaptation (4.26)-(4.28), reused by chapter 6 (6.32)-(6.34)
# --------------------------------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class SuperTwistingParams:
    """Gains of the (adaptive) super-twisting law, one entry per output channel (table 4.1 by default).

    Args:
        sampling_time_s: T_e, the controller's sampling time [s], > 0 (table 4.1: 1 ms).
        omega_alpha: omega_alpha of (4.27) per channel, > 0 (table 4.1: 200, 200, 200, 20).
        gamma: gamma of (4.27) per channel, > 0 (0.8).
        eta: eta of (4.27), the growth rate of alpha below alpha_min [1/s], > 0 (0.1).
        epsilon: epsilon of beta = 2 epsilon alpha (4.27), > 0 (1).
        alpha_min: alpha_m of (4.27), > 0 (0.1); alpha never drops below it.
        alpha_initial: alpha(0) per channel, > 0; with ``adaptive=False`` the fixed gains (the standard
            STC of sec 4.4.3 uses 20, 20, 20, 2). The thesis does not give alpha(0) for the ASTC.
        u_m: bound of the super-twisting term per channel, > 0, in the channel's virtual-control unit
            (m/s^4 for the relative-degree-4 position outputs, rad/s^2 for yaw). Not printed in the thesis.
        adaptive: True for the ASTC (4.27), False for the standard STC (alpha constant).
    """

    sampling_time_s: float = 1e-3
    omega_alpha: typing.Tuple[float, ...] = (200.0, 200.0, 200.0, 20.0)
    gamma: typing.Tuple[float, ...] = (0.8, 0.8, 0.8, 0.8)
    eta: typing.Tuple[float, ...] = (0.1, 0.1, 0.1, 0.1)
    epsilon: typing.Tuple[float, ...] = (1.0, 1.0, 1.0, 1.0)
    alpha_min: float = 0.1
    alpha_initial: typing.Tuple[float, ...] = (1.0, 1.0, 1.0, 1.0)
    u_m: typing.Tuple[float, ...] = (100.0, 100.0, 100.0, 20.0)
    adaptive: bool = True

    def __post_init__(self):
        T_e = self.sampling_time_s
        if not (math.isfinite(T_e) and T_e > 0):
            raise ValueError(f"SuperTwistingParams.sampling_time_s = {T_e!r}: must be a finite number > 0")
        if not (math.isfinite(self.alpha_min) and self.alpha_min > 0):
            raise ValueError(f"SuperTwistingParams.alpha_min = {self.alpha_min!r}: must be a finite "
                             "number > 0")
        n = len(tuple(self.omega_alpha))
        if n < 1:
            raise ValueError("SuperTwistingParams.omega_alpha = (): needs at least one channel")
        for name in ("omega_alpha", "gamma", "eta", "epsilon", "alpha_initial", "u_m"):
            values = _tuple_of(f"SuperTwistingParams.{name}", getattr(self, name), n)
            _all_positive(f"SuperTwistingParams.{name}", values)
            object.__setattr__(self, name, values)
        if self.adaptive and min(self.alpha_initial) < self.alpha_min:
            raise ValueError(f"SuperTwistingParams.alpha_initial = {self.alpha_initial!r}: must be >= "
                             f"alpha_min = {self.alpha_min!r} when adaptive")

    @property
    def num_channels(self) -> int:
        return len(self.omega_alpha)

    @classmethod
    def standard_stc(cls, alpha=(20.0, 20.0, 20.0, 2.0), **kwargs) -> "SuperTwistingParams":
        """The standard STC of sec 4.4.3: adaptation off, fixed alpha (default [20, 20, 20, 2])."""
        return cls(alpha_initial=tuple(alpha), adaptive=False, **kwargs)


class SuperTwistingLaw:
    """The super-twisting law (4.26) with the gain adaptation (4.27)-(4.28), per channel, at T_e.

    For each channel i with sliding variable sigma_i, integrator state v_i and gain alpha_i::

        w_i       = -alpha_i |sigma_i|^(1/2) sign(sigma_i) + v_i                    (4.26)
        v_i'      = -w_i                 if |w_i| > u_m,i
                  = -beta_i sign(sigma_i) otherwise,   beta_i = 2 epsilon_i alpha_i   (4.26), (4.27)
        alpha_i'  = omega_alpha,i sqrt(gamma_i / 2) sign(|sigma_i| - mu_i)  if alpha_i > alpha_m
                  = eta_i                                                 otherwise   (4.27)
        mu_i      = 4 alpha_i T_e                                                    (4.28)

    ``w`` is the virtual control, in units of the channel's r-th output derivative; the caller maps it to
    actuators through b(z)^-1 (the thesis' ubar_sm = b^-1 w). v and alpha advance by one explicit Euler
    step of T_e; alpha is kept >= alpha_m (the continuous law never crosses it; one Euler step of
    omega_alpha sqrt(gamma/2) T_e could). With ``adaptive=False`` alpha stays at its initial value.
    """

    def __init__(self, params: SuperTwistingParams):
        self.params = params
        self._T_e = params.sampling_time_s
        self._rate = np.asarray(params.omega_alpha) * np.sqrt(np.asarray(params.gamma) / 2.0)
        self._eta = np.asarray(params.eta)
        self._two_eps = 2.0 * np.asarray(params.epsilon)
        self._u_m = np.asarray(params.u_m)
        self._alpha_min = params.alpha_min
        self._adaptive = params.adaptive

    @property
    def num_channels(self) -> int:
        return self.params.num_channels

    def initial_alpha(self) -> np.ndarray:
        return np.asarray(self.params.alpha_initial, dtype=float)

    def boundary_layer(self, alpha) -> np.ndarray:
        """mu = 4 alpha T_e (4.28)."""
        return 4.0 * self._T_e * np.asarray(alpha)

    def step(self, sigma, v, alpha):
        """One sample: returns ``(w, v_next, alpha_next)`` for the current sigma, v and alpha."""
        sign = np.sign(sigma)
        w = -alpha * np.sqrt(np.abs(sigma)) * sign + v
        v_dot = np.where(np.abs(w) > self._u_m, -w, -self._two_eps * alpha * sign)
        v_next = v + self._T_e * v_dot
        if not self._adaptive:
            return w, v_next, alpha
        alpha_dot = np.where(alpha > self._alpha_min,
                             self._rate * np.sign(np.abs(sigma) - 4.0 * self._T_e * alpha), self._eta)
        return w, v_next, np.maximum(alpha + self._T_e * alpha_dot, self._alpha_min)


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
        I = np.asarray(inertia_matrix, dtype=float)
        if not (math.isfinite(mass_kg) and mass_kg > 0):
            raise ValueError(f"QuadrotorRegularForm.mass_kg = {mass_kg!r}: must be > 0")
        if I.shape != (3, 3) or not np.allclose(I, I.T) or not np.all(np.linalg.eigvalsh(I) > 0):
            raise ValueError(f"QuadrotorRegularForm.inertia_matrix = {I.tolist()}: must be 3x3 symmetric "
                             "positive definite")
        if not (math.isfinite(gravity_mps2) and gravity_mps2 > 0):
            raise ValueError(f"QuadrotorRegularForm.gravity_mps2 = {gravity_mps2!r}: must be > 0")
        self.mass_kg = float(mass_kg)
        self.gravity_mps2 = float(gravity_mps2)
        self.inertia_matrix = I
        self._I_inv = np.linalg.inv(I)
        # -[e3]x I^-1: the body torque's effect on wdot x e3.
        self._E3X_I_INV = -np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]]) @ self._I_inv
        self._cos_limit = math.sin(PITCH_SINGULARITY_MARGIN)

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
        phi, theta = rpy[0], rpy[1]
        cphi, sphi = math.cos(phi), math.sin(phi)
        cth, sth = math.cos(theta), math.sin(theta)
        if not rho > 0:
            raise ValueError(f"QuadrotorRegularForm: thrust rho = {rho!r} N makes b(z) singular "
                             "(Assumption 4.2 needs rho > 0)")
        if abs(cphi) < self._cos_limit or abs(cth) < self._cos_limit:
            raise ValueError(f"QuadrotorRegularForm: roll {phi!r}, pitch {theta!r} rad make b(z) singular "
                             f"(Assumption 4.2 needs both in (-pi/2, pi/2), margin {PITCH_SINGULARITY_MARGIN})")
        R = RollPitchYaw(rpy).ToRotationMatrix().matrix()
        m = self.mass_kg
        p, q, r = w_B
        Iw = self.inertia_matrix @ w_B
        wdot0 = self._I_inv @ np.array([Iw[1] * r - Iw[2] * q, Iw[2] * p - Iw[0] * r, Iw[0] * q - Iw[1] * p])
        w_x_e3 = np.array([q, -p, 0.0])
        w_x_w_x_e3 = np.array([p * r, q * r, -p * p - q * q])  # w x (w x e3)
        Re3 = R[:, 2]
        per_mass = 1.0 / m if pddot_W is None else (Re3 @ pddot_W + self.gravity_mps2 * Re3[2]) / rho
        jerk = (zeta * Re3 + rho * (R @ w_x_e3)) * per_mass
        a = np.empty(4)
        a[:3] = R @ (2.0 * zeta * w_x_e3 + rho * w_x_w_x_e3 + rho * np.array([wdot0[1], -wdot0[0], 0.0])) / m
        b = np.zeros((4, 4))
        b[:3, 0] = Re3 / m
        b[:3, 1:] = (rho / m) * (R @ self._E3X_I_INV)
        # Third row of T (2.9) and its time derivative along (phi_dot, theta_dot) = rows 1, 2 of T w.
        T3 = np.array([0.0, sphi / cth, cphi / cth])
        phi_dot = p + (q * sphi + r * cphi) * sth / cth
        theta_dot = q * cphi - r * sphi
        T3_dot = np.array([0.0, (cphi * phi_dot * cth + sphi * sth * theta_dot) / cth ** 2,
                           (-sphi * phi_dot * cth + cphi * sth * theta_dot) / cth ** 2])
        a[3] = T3_dot @ w_B + T3 @ wdot0
        b[3, 1:] = T3 @ self._I_inv
        return a, b, jerk, float(T3 @ w_B)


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
            object.__setattr__(self, name, _tuple_of(f"AstcParams.{name}", getattr(self, name), 3))
        for k, axis in enumerate("xyz"):
            _check_hurwitz(f"AstcParams (lambda_1, lambda_2, lambda_3)[{axis}]",
                           np.array([self.lambda_1[k], self.lambda_2[k], self.lambda_3[k]]))
        if not (math.isfinite(self.lambda_yaw) and self.lambda_yaw > 0):
            raise ValueError(f"AstcParams.lambda_yaw = {self.lambda_yaw!r}: must be > 0 (Hurwitz "
                             "s + lambda_yaw)")
        if not isinstance(self.super_twisting, SuperTwistingParams):
            raise ValueError(f"AstcParams.super_twisting = {self.super_twisting!r}: must be "
                             "SuperTwistingParams")
        if self.super_twisting.num_channels != 4:
            raise ValueError(f"AstcParams.super_twisting has {self.super_twisting.num_channels} channels: "
                             "the quadrotor needs 4 (x, y, z, psi)")

    @property
    def sampling_time_s(self) -> float:
        return self.super_twisting.sampling_time_s

    @classmethod
    def standard_stc(cls, alpha=(20.0, 20.0, 20.0, 2.0), **kwargs) -> "AstcParams":
        """The standard STC of sec 4.4.3: same surfaces, adaptation off, fixed alpha."""
        return cls(super_twisting=SuperTwistingParams.standard_stc(alpha), **kwargs)


def wrap_angle(angle):
    """Angle(s) wrapped into [-pi, pi) [rad]."""
    return (np.asarray(angle) + np.pi) % (2.0 * np.pi) - np.pi


def _declare_published_state(system, initial, period_s, update, **blocks):
    """Declares one discrete state group updated every ``period_s`` by ``update`` and an output port per
    named block that copies it (no direct feedthrough). Returns (state index, ports in ``blocks`` order)."""
    index = system.DeclareDiscreteState(initial)
    system.DeclarePeriodicDiscreteUpdateEvent(period_s, 0.0, update)
    ticket = {system.discrete_state_ticket(index)}
    ports = []
    for name, block in blocks.items():
        size = len(range(len(initial))[block])
        ports.append(system.DeclareVectorOutputPort(
            name, BasicVector(size),
            lambda context, out, block=block: out.SetFromVector(
                context.get_discrete_state(index).value()[block]),
            prerequisites_of_calc=ticket))
    return index, ports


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


class AdaptiveSuperTwistingController(LeafSystem):
    """Adaptive super-twisting tracking controller of a quadrotor (4.23)-(4.28), at T_e.

    .. pydrake_system::

        name: AdaptiveSuperTwistingController
        input_ports:
        - x_measured
        - pddot_measured_W
        - position_reference
        - attitude_reference
        output_ports:
        - wrench_cmd
        - sigma
        - alpha
        - u_ff
        - u_sm

    Inputs:

    * ``x_measured`` (12): thesis state (4.5) ``[p_W (m), rpy (rad, ZYX), pdot_W (m/s), omega_B (rad/s, B)]``.
    * ``pddot_measured_W`` (3): measured acceleration p'' in W [m/s^2] (sec 4.4.1: the controller gets p,
      p', p'' and omega_B).
    * ``position_reference`` (15): ``[p_d, p_d', p_d'', p_d''', p_d'''']`` in W (m, s), continuous to snap.
    * ``attitude_reference`` (15): the trajectories layout; only psi_d, psi_d', psi_d'' are used.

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
        self._l1 = np.asarray(params.lambda_1)
        self._l2 = np.asarray(params.lambda_2)
        self._l3 = np.asarray(params.lambda_3)
        self._l_psi = params.lambda_yaw
        self._T_e = params.sampling_time_s
        self._jerk_from_acceleration = params.jerk_from_measured_acceleration

        self.x_measured_input = self.DeclareVectorInputPort("x_measured", STATE_SIZE)
        self.pddot_input = self.DeclareVectorInputPort("pddot_measured_W", 3)
        self.position_reference_input = self.DeclareVectorInputPort(
            "position_reference", POSITION_REFERENCE_SIZE)
        self.attitude_reference_input = self.DeclareVectorInputPort(
            "attitude_reference", ATTITUDE_REFERENCE_SIZE)

        initial = np.zeros(_STATE_SIZE)
        initial[_RHO] = model.weight_N
        initial[_ALPHA] = self.law.initial_alpha()
        self._state_index, ports = _declare_published_state(
            self, initial, self._T_e, self._update,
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
        ref = position_reference
        a, b, jerk, psi_dot = self.regular_form.evaluate(
            x[RPY], x[W_B], rho, zeta, pddot if self._jerk_from_acceleration else None)
        e = x[P_W] - ref[P_D]
        e1 = x[V_W] - ref[PDOT_D]
        e2 = pddot - ref[PDDOT_D]
        e3 = jerk - ref[P3_D]
        e_psi = float(wrap_angle(x[RPY][2] - attitude_reference[YAW_D]))
        e_psi_dot = psi_dot - attitude_reference[YAWDOT_D]
        sigma = np.empty(4)
        nu = np.empty(4)
        sigma[:3] = e3 + self._l3 * e2 + self._l2 * e1 + self._l1 * e
        sigma[3] = e_psi_dot + self._l_psi * e_psi
        nu[:3] = ref[P4_D] - self._l3 * e3 - self._l2 * e2 - self._l1 * e1
        nu[3] = attitude_reference[YAWDDOT_D] - self._l_psi * e_psi_dot
        return sigma, nu, a, b

    def _update(self, context, discrete_state):
        s = context.get_discrete_state(self._state_index).value()
        rho, zeta = s[_RHO], s[_ZETA]
        sigma, nu, a, b = self.sliding_variables(
            self.x_measured_input.Eval(context), self.pddot_input.Eval(context),
            self.position_reference_input.Eval(context), self.attitude_reference_input.Eval(context),
            rho, zeta)
        w, v_next, alpha_next = self.law.step(sigma, s[_V], s[_ALPHA])
        u_ff, u_sm = np.linalg.solve(b, np.column_stack([nu - a, w])).T
        u = u_ff + u_sm
        T_e = self._T_e
        out = np.empty(_STATE_SIZE)
        out[_RHO] = rho + T_e * zeta + 0.5 * T_e * T_e * u[0]
        out[_TAU] = u[1:]
        out[_ZETA] = zeta + T_e * u[0]
        out[_V] = v_next
        out[_ALPHA] = alpha_next
        out[_SIGMA] = sigma
        out[_U_FF] = u_ff
        out[_U_SM] = u_sm
        discrete_state.get_mutable_vector(self._state_index).SetFromVector(out)


# --------------------------------------------------------------------------------------------------
# Chapter 6: ASTC of the fully actuated multirotor (6.17)-(6.35)
# --------------------------------------------------------------------------------------------------
def _cross(u, v) -> np.ndarray:
    """u x v for 3-vectors (np.cross costs ~10x more per call at the controller rate)."""
    return np.array([u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]])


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
    (the printed f(5,1) of (6.19) has ``r cos(phi)``, DESIGN.md). b is singular only where T is, at
    |theta| = pi/2 (Assumption 6.2); :meth:`evaluate` refuses pitches within
    ``so3.PITCH_SINGULARITY_MARGIN`` of it with a ValueError.

    Args:
        mass_kg: m [kg] of the model, > 0.
        inertia_matrix: I_B [kg m^2] (3x3, symmetric positive definite) of the model.
        gravity_mps2: g [m/s^2], > 0.
    """

    def __init__(self, mass_kg: float, inertia_matrix, gravity_mps2: float):
        # The same checks (and messages) as the quadrotor's regular form.
        QuadrotorRegularForm(mass_kg, inertia_matrix, gravity_mps2)
        self.mass_kg = float(mass_kg)
        self.gravity_mps2 = float(gravity_mps2)
        self.inertia_matrix = np.asarray(inertia_matrix, dtype=float)
        self._I_inv = np.linalg.inv(self.inertia_matrix)
        self._cos_limit = math.sin(PITCH_SINGULARITY_MARGIN)

    @classmethod
    def from_params(cls, params: MultirotorParams) -> "FullyActuatedRegularForm":
        return cls(params.mass_kg, params.inertia_matrix, params.gravity_mps2)

    def body_rate_form(self, rpy, w_B):
        """``(a (6), b (6x6), R_WB)`` of ``[p''; w'] = a + b Lambda`` (m/s^2 in W, rad/s^2 in B)."""
        R = RollPitchYaw(rpy).ToRotationMatrix().matrix()
        w = np.asarray(w_B, dtype=float)
        a = np.empty(6)
        a[:3] = (0.0, 0.0, -self.gravity_mps2)
        a[3:] = -self._I_inv @ _cross(w, self.inertia_matrix @ w)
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
            values = _tuple_of(f"FullyActuatedAstcParams.{name}", getattr(self, name), 3)
            _all_positive(f"FullyActuatedAstcParams.{name}", values)
            object.__setattr__(self, name, values)
        if not isinstance(self.super_twisting, SuperTwistingParams):
            raise ValueError(f"FullyActuatedAstcParams.super_twisting = {self.super_twisting!r}: must be "
                             "SuperTwistingParams")
        if self.super_twisting.num_channels != 6:
            raise ValueError(f"FullyActuatedAstcParams.super_twisting has {self.super_twisting.num_channels} "
                             "channels: the fully actuated vehicle needs 6 (x, y, z, roll, pitch, yaw)")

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
        output_ports:
        - wrench_cmd
        - sigma
        - alpha
        - u_ff
        - u_sm

    Inputs:

    * ``x_measured`` (12): thesis state ``[p_W (m), rpy (rad, ZYX), pdot_W (m/s), omega_B (rad/s, B)]``.
    * ``position_reference`` (15): ``[p_a, p_a', p_a'', ...]`` in W (m, s); p_a, p_a', p_a'' are used
      (relative degree 2: no jerk, no acceleration measurement).
    * ``attitude_reference`` (15): the trajectories layout; R_a = R(rpy_a), w_a and w_a' (in the reference
      frame A) are used.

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
        self.params = params
        self.model = model
        self.regular_form = FullyActuatedRegularForm.from_params(model)
        self.law = SuperTwistingLaw(params.super_twisting)
        self.sampling_time_s = params.sampling_time_s
        self._l_p = np.asarray(params.lambda_position)
        self._l_R = np.asarray(params.lambda_orientation)
        self._I = model.inertia_matrix

        self.x_measured_input = self.DeclareVectorInputPort("x_measured", STATE_SIZE)
        self.position_reference_input = self.DeclareVectorInputPort(
            "position_reference", POSITION_REFERENCE_SIZE)
        self.attitude_reference_input = self.DeclareVectorInputPort(
            "attitude_reference", ATTITUDE_REFERENCE_SIZE)

        initial = np.zeros(_FA_STATE_SIZE)
        initial[2] = model.weight_N
        initial[_FA_ALPHA] = self.law.initial_alpha()
        self._state_index, ports = _declare_published_state(
            self, initial, self.sampling_time_s, self._update,
            wrench_cmd=_FA_WRENCH, sigma=_FA_SIGMA, alpha=_FA_ALPHA, u_ff=_FA_U_FF, u_sm=_FA_U_SM)
        (self.wrench_cmd_output, self.sigma_output, self.alpha_output, self.u_ff_output,
         self.u_sm_output) = ports

    def sliding_variables(self, x, position_reference, attitude_reference):
        """``(sigma (6), nu (6), a (6), b (6x6))`` of (6.30) at one sample (see the class doc)."""
        from drake_hri.trajectories import RPY_D, W_D, WDOT_D
        x = np.asarray(x, dtype=float)
        if not np.all(np.isfinite(x)):
            raise ValueError(f"FullyActuatedAstcController.x_measured = {x}: non-finite entry")
        ref = np.asarray(position_reference, dtype=float)
        att = np.asarray(attitude_reference, dtype=float)
        w = x[W_B]
        a, b, R = self.regular_form.body_rate_form(x[RPY], w)
        R_a = RollPitchYaw(att[RPY_D]).ToRotationMatrix().matrix()
        e_p = x[P_W] - ref[P_D]
        e_v = x[V_W] - ref[PDOT_D]
        Rt_Ra = R.T @ R_a
        S = R_a.T @ R - Rt_Ra
        e_R = 0.5 * np.array([S[2, 1], S[0, 2], S[1, 0]])
        w_a_B = Rt_Ra @ att[W_D]
        e_w = w - w_a_B
        E = 0.5 * (np.trace(Rt_Ra) * np.eye(3) - Rt_Ra)
        sigma = np.concatenate([e_v + self._l_p * e_p, e_w + self._l_R * e_R])
        nu = np.concatenate([ref[PDDOT_D] - self._l_p * e_v,
                             -_cross(w, w_a_B) + Rt_Ra @ att[WDOT_D] - self._l_R * (E @ e_w)])
        return sigma, nu, a, b

    def _update(self, context, discrete_state):
        s = context.get_discrete_state(self._state_index).value()
        sigma, nu, a, b = self.sliding_variables(
            self.x_measured_input.Eval(context), self.position_reference_input.Eval(context),
            self.attitude_reference_input.Eval(context))
        w, v_next, alpha_next = self.law.step(sigma, s[_FA_V], s[_FA_ALPHA])
        # b = diag(R / m, I^-1): its inverse is diag(m R^T, I).
        b_inv = np.zeros((6, 6))
        m = self.regular_form.mass_kg
        b_inv[:3, :3] = (m * m) * b[:3, :3].T
        b_inv[3:, 3:] = self._I
        u_ff = b_inv @ (nu - a)
        u_sm = b_inv @ w
        out = np.empty(_FA_STATE_SIZE)
        out[_FA_WRENCH] = u_ff + u_sm
        out[_FA_V] = v_next
        out[_FA_ALPHA] = alpha_next
        out[_FA_SIGMA] = sigma
        out[_FA_U_FF] = u_ff
        out[_FA_U_SM] = u_sm
        discrete_state.get_mutable_vector(self._state_index).SetFromVector(out)
