"""Interaction low-pass (3.20) and mass-spring-damper admittance reference shaping (3.21, 6.15).

Both are linear time-invariant systems driven by a signal that is piecewise constant between the
estimator's updates (the wrench split is a zero-order hold at period T), so both are discretised exactly:
``x_{k+1} = exp(A T) x_k + int_0^T exp(A s) ds B u_k`` (:func:`zoh_discretize`), evaluated once at
construction. Python runs only at the estimator rate; the continuous plant's integrator never calls them.
The station adds the thesis' admittances (no limit) as parts of the loop's builder instead:
:class:`AdmittanceSystems` is a Drake ``LinearSystem`` (update and outputs in C++, no Python per tick) and
:class:`OrientationAdmittanceSystems` a ``LinearSystem`` update with one Python output (its body rates are
not linear); each gives its LeafSystem's outputs (tests/test_admittance_systems.py).

Beyond the thesis, both admittances take an optional limit that keeps the reference inside what the
vehicle can fly (:mod:`drake_hri.wrench_set`): the admittance is then driven by a *limited* force or
torque, the one whose exact mass-spring-damper response needs an admissible wrench, instead of the
estimate itself; without a limit the code path is the thesis' one, unchanged.

Admittance in deviation coordinates. With ``e = p_a - p_d``, (3.21)

    pddot_a = (F_a + D (pdot_d - pdot_a) + S (p_d - p_a) + M pddot_d) / M

becomes ``M eddot + D edot + S e = F_a``: a mass-spring-damper driven by the filtered interaction force
only. The shaped reference is ``p_a = p_d + e`` and its derivatives, so the admittance never integrates the
desired trajectory itself (no drift of p_a away from p_d from integration error when F_a = 0).
"""

from __future__ import annotations

import dataclasses
import math
import typing

import numpy as np
from pydrake.systems.framework import LeafSystem

from drake_hri.so3 import PITCH_SINGULARITY_MARGIN, body_rates_into, euler_axes
from drake_hri.systems_util import kernel
from drake_hri.trajectories import POSITION_REFERENCE_SIZE
from drake_hri.validation import positive


def zoh_discretize(A, B, period_s: float) -> typing.Tuple[np.ndarray, np.ndarray]:
    """(A_d, B_d) of the zero-order-hold discretisation of ``xdot = A x + B u`` over ``period_s``.

    ``exp([[A, B], [0, 0]] T) = [[A_d, B_d], [0, I]]``, computed by scaling and squaring with a 12-term
    Taylor series (relative error near machine precision for the small, well-scaled matrices used here).
    """
    A = np.atleast_2d(np.asarray(A, dtype=float))
    B = np.asarray(B, dtype=float).reshape(A.shape[0], -1)
    n, m = B.shape
    M = np.zeros((n + m, n + m))
    M[:n, :n] = A * period_s
    M[:n, n:] = B * period_s
    squarings = max(0, int(math.ceil(math.log2(max(np.abs(M).sum(axis=1).max(), 1e-300)))) + 1)
    X = M / 2.0 ** squarings
    E = np.eye(n + m)
    term = np.eye(n + m)
    for k in range(1, 13):
        term = term @ X / k
        E = E + term
    for _ in range(squarings):
        E = E @ E
    return E[:n, :n], E[:n, n:]


def mass_spring_damper_zoh(M, D, S, period_s: float) -> typing.Tuple[np.ndarray, np.ndarray]:
    """(A_d, B_d) of ``M e'' + D e' + S e = u`` per axis (M, D, S of 3 axes), state ``[e, e']`` (6), u (3) held
    over ``period_s`` (:func:`zoh_discretize`): the update of both admittances."""
    A = np.zeros((6, 6))
    A[:3, 3:] = np.eye(3)
    A[3:, :3] = -np.diag(S / M)
    A[3:, 3:] = -np.diag(D / M)
    B = np.vstack([np.zeros((3, 3)), np.diag(1.0 / M)])
    return zoh_discretize(A, B, period_s)


@kernel
def zoh_step(Ad, x, Bd, u, out):
    """``out = Ad x + Bd u`` (the update of :func:`zoh_discretize`'s system), compiled, sums in index order;
    returns whether every entry of u is finite."""
    total = 0.0
    for k in range(u.size):
        total += u[k]
    for i in range(x.size):
        free = 0.0
        for j in range(x.size):
            free += Ad[i, j] * x[j]
        forced = 0.0
        for k in range(u.size):
            forced += Bd[i, k] * u[k]
        out[i] = free + forced
    return math.isfinite(total)


def _per_axis(value, size: int, name: str, *, allow_zero: bool) -> np.ndarray:
    arr = np.broadcast_to(np.asarray(value, dtype=float), (size,)).copy() if np.ndim(value) == 0 \
        else np.asarray(value, dtype=float)
    if arr.shape != (size,) or not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} = {value!r}: need a finite scalar or {size} finite values")
    if np.any(arr < 0) or (not allow_zero and np.any(arr == 0)):
        raise ValueError(f"{name} = {value!r}: every entry must be {'>= 0' if allow_zero else '> 0'}")
    return arr


@dataclasses.dataclass
class InteractionLowPassParams:
    """The 2nd-order low-pass of (3.20): ``F_a = w_n^2 / (s^2 + 2 zeta w_n s + w_n^2) F_int``, w_n = 1/t_fi.

    With ``damping_ratio = 1`` (default) this is two first-order lags of time constant t_fi in series, with
    no overshoot (the thesis gives the order and t_fi only).

    Args:
        time_constant_s: t_fi [s], > 0 (table 3.1: 0.35 s).
        damping_ratio: zeta [-], > 0.
        period_s: update period [s], > 0 (the estimator's, table 3.1: 8 ms).
    """

    time_constant_s: float = 0.35
    damping_ratio: float = 1.0
    period_s: float = 0.008

    def __post_init__(self):
        positive(self.time_constant_s, "InteractionLowPassParams.time_constant_s")
        positive(self.damping_ratio, "InteractionLowPassParams.damping_ratio")
        positive(self.period_s, "InteractionLowPassParams.period_s")


class InteractionLowPass(LeafSystem):
    """Second-order low-pass filter of the interaction force, (3.20), discretised exactly.

    .. pydrake_system::

        name: InteractionLowPass
        input_ports:
        - F_int
        output_ports:
        - F_a
        - F_a_derivatives

    * ``F_int`` (size): the signal to smooth, e.g. ``WrenchSplitter.wrench_int_W`` forces [N, W].
    * ``F_a`` (size): the filtered signal (same unit and frame), the admittance force of (3.20).
    * ``F_a_derivatives`` (2 size): ``[dF_a/dt, d^2F_a/dt^2]`` (the second from the filter ODE with the
      held input), for the jerk and snap of the admittance reference.

    Outputs copy the discrete state (no direct feedthrough). Per axis the state is ``[F_a, dF_a/dt]`` plus
    the held input; an update at t_k reads F_int(t_k) and stores the filter's exact state at t_k + T.

    Args:
        params: InteractionLowPassParams.
        size: number of filtered channels (3 for a force, 6 for a wrench), >= 1.
    """

    def __init__(self, params: InteractionLowPassParams = None, *, size: int = 3):
        super().__init__()
        _check_size(size, "InteractionLowPass")
        self._params = params or InteractionLowPassParams()
        self._size = size
        self._wn, self._zeta, self._Ad, self._Bd = _low_pass_zoh(self._params)
        self._state = self.DeclareDiscreteState(3 * size)  # [F_a, dF_a, u_held]
        self._number = int(self._state)  # the faster argument of the state reads
        self.DeclarePeriodicDiscreteUpdateEvent(self._params.period_s, 0.0, self._update)
        self.F_int_input = self.DeclareVectorInputPort("F_int", size)
        ticket = {self.discrete_state_ticket(self._state)}
        self.F_a_output = self.DeclareVectorOutputPort("F_a", size, self._calc_F_a,
                                                       prerequisites_of_calc=ticket)
        self.F_a_derivatives_output = self.DeclareVectorOutputPort(
            "F_a_derivatives", 2 * size, self._calc_derivatives, prerequisites_of_calc=ticket)

    @property
    def filter_params(self) -> InteractionLowPassParams:
        return self._params

    def _update(self, context, discrete_state):
        _low_pass_step(context.get_discrete_state().value(self._number), self.F_int_input.Eval(context),
                       self._Ad, self._Bd, discrete_state.get_mutable_value(self._number))

    def _calc_F_a(self, context, output):
        output.SetFromVector(context.get_discrete_state().value(self._number)[:self._size])

    def _calc_derivatives(self, context, output):
        _low_pass_rates(context.get_discrete_state().value(self._number), self._wn, self._zeta,
                        output.get_mutable_value())


def _check_size(size, owner: str) -> None:
    if not (isinstance(size, (int, np.integer)) and size >= 1):
        raise ValueError(f"{owner} size = {size!r}: must be an integer >= 1")


def _low_pass_zoh(params: InteractionLowPassParams):
    """(w_n, zeta, Ad (2x2), Bd (2)) of (3.20) per channel, state [F_a, F_a'], input held over the period."""
    wn, zeta = 1.0 / params.time_constant_s, params.damping_ratio
    Ad, Bd = zoh_discretize([[0.0, 1.0], [-wn * wn, -2.0 * zeta * wn]], [[0.0], [wn * wn]], params.period_s)
    return wn, zeta, Ad, Bd[:, 0]


@kernel
def _low_pass_step(x, u, Ad, Bd, new):
    """The exact update of (3.20) per channel: [F_a, F_a'] <- Ad [F_a, F_a'] + Bd u, and the held u."""
    s = u.size
    for i in range(s):
        f, fdot = x[i], x[s + i]
        new[i] = Ad[0, 0] * f + Ad[0, 1] * fdot + Bd[0] * u[i]
        new[s + i] = Ad[1, 0] * f + Ad[1, 1] * fdot + Bd[1] * u[i]
        new[2 * s + i] = u[i]


@kernel
def _low_pass_rates(x, wn, zeta, out):
    """[F_a', F_a''] with F_a'' = w_n^2 (u - F_a) - 2 zeta w_n F_a' from the filter ODE and the held u."""
    s = x.size // 3
    for i in range(s):
        out[i] = x[s + i]
        out[s + i] = wn ** 2 * (x[2 * s + i] - x[i]) - 2.0 * zeta * wn * x[s + i]


@dataclasses.dataclass
class AdmittanceParams:
    """Virtual mass, damping and stiffness of (3.21) (per axis; table 3.1: D = 1, S = 0).

    The thesis does not print M; the default is the vehicle's mass (1.5 kg, table 3.1), so the admittance
    reference accelerates under F_a as the real vehicle would. D and S "define a Hurwitz polynomial"
    M s^2 + D s + S; S = 0 (a free mass with damping, sec 3.8.1) is allowed.

    Args:
        mass_kg: M [kg], > 0 (scalar or 3 values).
        damping_Nspm: D [N s/m], >= 0 (scalar or 3 values).
        stiffness_Npm: S [N/m], >= 0 (scalar or 3 values).
        period_s: update period [s], > 0.
    """

    mass_kg: typing.Any = 1.5
    damping_Nspm: typing.Any = 1.0
    stiffness_Npm: typing.Any = 0.0
    period_s: float = 0.008

    def __post_init__(self):
        self.mass = _per_axis(self.mass_kg, 3, "AdmittanceParams.mass_kg", allow_zero=False)
        self.damping = _per_axis(self.damping_Nspm, 3, "AdmittanceParams.damping_Nspm", allow_zero=True)
        self.stiffness = _per_axis(self.stiffness_Npm, 3, "AdmittanceParams.stiffness_Npm", allow_zero=True)
        positive(self.period_s, "AdmittanceParams.period_s")


class Admittance(LeafSystem):
    """Mass-spring-damper shaping of a desired trajectory by the admittance force, (3.21) / (6.15).

    .. pydrake_system::

        name: Admittance
        input_ports:
        - position_reference
        - F_a
        - F_a_derivatives
        output_ports:
        - admittance_reference
        - deviation

    * ``position_reference`` (15): desired ``[p_d, pdot_d, pddot_d, jerk_d, snap_d]`` in W (m, s), the
      layout of :class:`drake_hri.trajectories.ReferenceSource`.
    * ``F_a`` (3): admittance force in W [N] (:class:`InteractionLowPass` output).
    * ``F_a_derivatives`` (6, optional): ``[dF_a/dt, d^2F_a/dt^2]``; unconnected means zero (the jerk and
      snap of the output then lack the force's contribution).
    * ``admittance_reference`` (15): ``[p_a, pdot_a, pddot_a, jerk_a, snap_a]`` in W, the same layout, for
      the tracking controller.
    * ``deviation`` (6): ``[e, edot] = [p_a - p_d, pdot_a - pdot_d]`` [m, m/s].

    State: ``[e, edot]`` (discrete, exact ZOH update with F_a held over the period). The outputs add the
    state to the current desired trajectory (direct feedthrough from ``position_reference`` and the force
    inputs, none through the state).

    **Wrench-set limit** (``limit``, beyond the thesis). With F_a the estimated external force (the
    chapter-6 wiring, F_a = F_ext_hat_W), the reference acceleration ``A = p_d'' + e''`` needs the force
    ``m (A + g e3) - F_a`` (and, fully actuated, the torque of the attitude reference: see
    :mod:`drake_hri.wrench_set`). Each tick, with ``A_adm`` the admittance's own acceleration and
    ``A_free = F_a / m`` the one that needs hover only (the reference yields to the push like the free
    vehicle), the reference takes ``A = A_free + s (A_adm - A_free)`` with the largest s in [0, 1] whose
    need lies in the set (``limit.limited_force``, closed form). The admittance is then driven by the
    force that gives this A, ``F_lim = M (A - p_d'') + D edot + S e`` (F_lim = F_a when s = 1): the update
    at t_k computes F_lim from its inputs at t_k, integrates it exactly over the period and stores it,
    and the outputs until the next update use the stored F_lim (the acceleration the state is
    integrating; no direct feedthrough from the force). The velocity follows from A: it cannot be bounded
    by itself, since a push larger than the vehicle can resist must accelerate the reference (A = 0
    needs ``-F_a``). Extra ports with a limit:

    * ``attitude_reference`` (15, only for a set with ``needs_attitude``): the attitude reference the
      controller follows (e.g. :class:`OrientationAdmittance`'s output), for the force's body frame and
      the torque need.
    * ``tau_a`` (3, idem): the estimated external torque in B [N m].
    * ``F_a_limited`` (3, output): the stored F_lim [N, W], what drives the admittance.

    ``F_a_derivatives`` is not used with a limit (the limited force's derivatives are unknown: the
    reference's jerk and snap then carry the state's terms only).

    Args:
        params: AdmittanceParams.
        limit: None (the thesis) or a set of :mod:`drake_hri.wrench_set` (:class:`RotorWrenchSet`,
            :class:`ThrustTiltSet`) built for the vehicle that tracks the reference.
    """

    def __init__(self, params: AdmittanceParams = None, limit=None):
        super().__init__()
        self._params = params or AdmittanceParams()
        self._limit = limit
        p = self._params
        self._Ad, self._Bd = mass_spring_damper_zoh(p.mass, p.damping, p.stiffness, p.period_s)
        self._state = self.DeclareDiscreteState(6)
        self._number = int(self._state)  # the faster argument of the state reads
        self.DeclarePeriodicDiscreteUpdateEvent(p.period_s, 0.0, self._update)
        self.position_reference_input = self.DeclareVectorInputPort("position_reference",
                                                                    POSITION_REFERENCE_SIZE)
        self.F_a_input = self.DeclareVectorInputPort("F_a", 3)
        self.F_a_derivatives_input = self.DeclareVectorInputPort("F_a_derivatives", 6)
        self._no_rates = np.zeros(6)
        self._force = self.F_a_input.Eval
        reference_prerequisites = {self.all_sources_ticket()}
        if limit is not None:
            if not hasattr(limit, "limited_force"):
                raise ValueError(f"Admittance limit = {limit!r}: must be a drake_hri.wrench_set set "
                                 "(RotorWrenchSet or ThrustTiltSet) or None")
            if limit.needs_attitude:
                from drake_hri.trajectories import ATTITUDE_REFERENCE_SIZE
                self.attitude_reference_input = self.DeclareVectorInputPort("attitude_reference",
                                                                            ATTITUDE_REFERENCE_SIZE)
                self.tau_a_input = self.DeclareVectorInputPort("tau_a", 3)
            self._limited_state = self.DeclareDiscreteState(3)
            limited_ticket = {self.discrete_state_ticket(self._limited_state)}
            self.F_a_limited_output = self.DeclareStateOutputPort("F_a_limited", self._limited_state)
            self._force = self.F_a_limited_output.Eval
            reference_prerequisites = {self.discrete_state_ticket(self._state), *limited_ticket,
                                       self.position_reference_input.ticket()}
        self.admittance_reference_output = self.DeclareVectorOutputPort(
            "admittance_reference", POSITION_REFERENCE_SIZE, self._calc_reference,
            prerequisites_of_calc=reference_prerequisites)
        self.deviation_output = self.DeclareStateOutputPort("deviation", self._state)

    @property
    def admittance_params(self) -> AdmittanceParams:
        return self._params

    @property
    def limit(self):
        return self._limit

    def _update(self, context, discrete_state):
        x = context.get_discrete_state().value(self._number)
        F = self.F_a_input.Eval(context) if self._limit is None else self.limited_force(context)[:3]
        if not zoh_step(self._Ad, x, self._Bd, F, discrete_state.get_mutable_value(self._number)):
            raise ValueError(f"Admittance.F_a = {self.F_a_input.Eval(context)}: non-finite entry at t = "
                             f"{context.get_time()} s")
        if self._limit is not None:
            discrete_state.get_mutable_vector(self._limited_state).SetFromVector(F)

    def limited_force(self, context) -> np.ndarray:
        """``[F_lim (3), s]`` of the wrench-set limit (class doc) from the state and inputs in ``context``."""
        p = self._params
        x = context.get_discrete_state().value(self._number)
        pddot_d = self.position_reference_input.Eval(context)[6:9]
        if self._limit.needs_attitude:
            return self._limit.limited_force(x[:3], x[3:], self.F_a_input.Eval(context), pddot_d, p.mass,
                                             p.damping, p.stiffness, self.attitude_reference_input.Eval(context),
                                             self.tau_a_input.Eval(context))
        return self._limit.limited_force(x[:3], x[3:], self.F_a_input.Eval(context), pddot_d, p.mass, p.damping,
                                         p.stiffness)

    def _calc_reference(self, context, output):
        rates = (self.F_a_derivatives_input.Eval(context)
                 if self._limit is None and self.F_a_derivatives_input.HasValue(context) else self._no_rates)
        p = self._params
        _add_deviation(self.position_reference_input.Eval(context), context.get_discrete_state().value(self._number),
                       self._force(context), rates, p.mass, p.damping, p.stiffness, output.get_mutable_value())


@kernel
def _add_deviation(reference, x, F_a, rates, M, D, S, out):
    """``out`` (15, the position reference layout) = ``reference`` plus e and its derivatives 1..4 per axis,
    from the state x = [e, e'] and M e'' + D e' + S e = F_a differentiated twice with ``rates`` =
    [F_a', F_a'']."""
    for i in range(3):
        e, edot = x[i], x[3 + i]
        eddot = (F_a[i] - D[i] * edot - S[i] * e) / M[i]
        e3 = (rates[i] - D[i] * eddot - S[i] * edot) / M[i]
        e4 = (rates[3 + i] - D[i] * e3 - S[i] * eddot) / M[i]
        out[i] = reference[i] + e
        out[3 + i] = reference[3 + i] + edot
        out[6 + i] = reference[6 + i] + eddot
        out[9 + i] = reference[9 + i] + e3
        out[12 + i] = reference[12 + i] + e4


# --------------------------------------------------------------------------------------------------
# Chapter 6: orientation admittance (6.16)
# --------------------------------------------------------------------------------------------------
@dataclasses.dataclass
class OrientationAdmittanceParams:
    """Virtual inertia, damping and stiffness of the orientation admittance (6.16) (table 6.1: 1, 1, 0).

    (6.16) acts on the roll-pitch-yaw angles: ``M_tau Theta_a'' = tau_a + D_tau (Theta_d' - Theta_a')
    + S_tau (Theta_d - Theta_a) + M_tau Theta_d''``. M_tau > 0; D_tau, S_tau >= 0 (S_tau = 0, a free
    rotor with damping, is the thesis' choice). The thesis prints them without units; with tau in N m
    and Theta in rad they are kg m^2, N m s/rad and N m/rad.

    Args:
        inertia_kgm2: M_tau, > 0 (scalar or 3 values, per roll / pitch / yaw).
        damping_Nmsprad: D_tau, >= 0 (scalar or 3 values).
        stiffness_Nmprad: S_tau, >= 0 (scalar or 3 values).
        period_s: update period [s], > 0 (the estimator's).
    """

    inertia_kgm2: typing.Any = 1.0
    damping_Nmsprad: typing.Any = 1.0
    stiffness_Nmprad: typing.Any = 0.0
    period_s: float = 0.001

    def __post_init__(self):
        self.inertia = _per_axis(self.inertia_kgm2, 3, "OrientationAdmittanceParams.inertia_kgm2",
                                 allow_zero=False)
        self.damping = _per_axis(self.damping_Nmsprad, 3, "OrientationAdmittanceParams.damping_Nmsprad",
                                 allow_zero=True)
        self.stiffness = _per_axis(self.stiffness_Nmprad, 3, "OrientationAdmittanceParams.stiffness_Nmprad",
                                   allow_zero=True)
        positive(self.period_s, "OrientationAdmittanceParams.period_s")


@kernel
def _tilt_barrier(attitude_reference, x, M, D, S, bound, brake, period, tau):
    """Replaces tau[0:2] (roll, pitch) in place by the barrier's limited torque (OrientationAdmittance doc)."""
    for i in range(2):
        spring_damper = D[i] * x[3 + i] + S[i] * x[i]
        accel = attitude_reference[6 + i] + (tau[i] - spring_damper) / M[i]
        angle = attitude_reference[i] + x[i]
        rate = attitude_reference[3 + i] + x[3 + i]
        v_hi = math.sqrt(2.0 * brake * max(bound - angle, 0.0))
        v_lo = -math.sqrt(2.0 * brake * max(bound + angle, 0.0))
        clipped = min(max(accel, (v_lo - rate) / period), (v_hi - rate) / period)
        if clipped != accel:
            tau[i] = M[i] * (clipped - attitude_reference[6 + i]) + spring_damper


@dataclasses.dataclass
class TiltLimit:
    """Bound on the roll and pitch of :class:`OrientationAdmittance`'s reference (beyond the thesis).

    Args:
        max_tilt_rad: |roll_a|, |pitch_a| <= this [rad], in (0, pi/2) (e.g.
            :meth:`drake_hri.wrench_set.RotorWrenchSet.max_hover_tilt_rad`: where hover stays feasible).
        brake_accel_radps2: the deceleration [rad/s^2] the reference may use to stop at the bound, > 0.
    """

    max_tilt_rad: float
    brake_accel_radps2: float = 1.0

    def __post_init__(self):
        v = float(self.max_tilt_rad)
        if not (math.isfinite(v) and 0.0 < v < 0.5 * math.pi):
            raise ValueError(f"TiltLimit.max_tilt_rad = {self.max_tilt_rad!r}: must lie in (0, pi/2)")
        positive(self.brake_accel_radps2, "TiltLimit.brake_accel_radps2")


class OrientationAdmittance(LeafSystem):
    """Mass-spring-damper shaping of a desired attitude by the interaction torque, (6.14), (6.16).

    .. pydrake_system::

        name: OrientationAdmittance
        input_ports:
        - attitude_reference
        - tau_a
        output_ports:
        - admittance_attitude_reference
        - deviation

    * ``attitude_reference`` (15): desired ``[rpy_d, rpydot_d, rpyddot_d, w_d, wdot_d]`` (ZYX, rad, s;
      w in the desired frame D), the layout of :class:`drake_hri.trajectories.ReferenceSource`.
    * ``tau_a`` (3): admittance torque [N m], the estimated interaction torque in the body frame B
      (6.14: ``tau_a = tau_int_hat``, e.g. ``MomentumObserver.tau_ext_B``).
    * ``admittance_attitude_reference`` (15): ``[Theta_a, Theta_a', Theta_a'', w_a, w_a']`` in the same
      layout, with ``w_a = vee(R_a^T R_a')`` and its derivative from the Euler rates (2.9), R_a = R(Theta_a)
      (ZYX), for the tracking controller's (6.28)-(6.29).
    * ``deviation`` (6): ``[e, e'] = [Theta_a - Theta_d, Theta_a' - Theta_d']`` [rad, rad/s].

    In deviation coordinates e = Theta_a - Theta_d, (6.16) is exactly ``M e'' + D e' + S e = tau_a``,
    integrated with the zero-order-hold discretisation (:func:`zoh_discretize`) of tau_a held over the
    period; Theta_a = Theta_d + e, so with tau_a = 0 the output is the desired attitude itself. The
    outputs add the state to the current desired attitude (direct feedthrough from both inputs, none
    through the state). ValueError if Theta_a comes within ``so3.PITCH_SINGULARITY_MARGIN`` of
    |pitch| = pi/2 (the Euler rates are singular there).

    **Tilt limit** (``tilt_limit``, beyond the thesis). A braking barrier keeps |roll_a| and |pitch_a|
    within b = ``max_tilt_rad``: each tick, for roll and pitch, the reference rate after the period must
    lie in ``[-sqrt(2 a_b (b + Theta_a)), sqrt(2 a_b (b - Theta_a))]`` (a_b = ``brake_accel_radps2``: the
    rates from which the reference still stops at the bound), so the reference acceleration
    ``Theta_a'' = Theta_d'' + e''`` is clipped to ``[(v_lo - Theta_a') / T, (v_hi - Theta_a') / T]``. The
    admittance is then driven by the torque giving that acceleration, ``tau_lim = M e'' + D e' + S e``
    (tau_lim = tau_a inside the band): the update at t_k computes it from its inputs at t_k, integrates it
    exactly over the period and stores it; the outputs until the next update use the stored tau_lim,
    published on ``tau_a_limited`` (3, output, N m; no direct feedthrough from the torque). Yaw is free.
    The sampled barrier may pass the bound by O(a_b T^2) before it holds.

    Args:
        params: OrientationAdmittanceParams.
        tilt_limit: None (the thesis) or a :class:`TiltLimit`.
    """

    def __init__(self, params: OrientationAdmittanceParams = None, tilt_limit: "TiltLimit" = None):
        super().__init__()
        from drake_hri.trajectories import ATTITUDE_REFERENCE_SIZE
        self._params = params or OrientationAdmittanceParams()
        if tilt_limit is not None and not isinstance(tilt_limit, TiltLimit):
            raise ValueError(f"OrientationAdmittance tilt_limit = {tilt_limit!r}: must be a TiltLimit or None")
        self._tilt_limit = tilt_limit
        p = self._params
        self._Ad, self._Bd = mass_spring_damper_zoh(p.inertia, p.damping, p.stiffness, p.period_s)
        self._state = self.DeclareDiscreteState(6)
        self._number = int(self._state)  # the faster argument of the state reads
        self.DeclarePeriodicDiscreteUpdateEvent(p.period_s, 0.0, self._update)
        self.attitude_reference_input = self.DeclareVectorInputPort("attitude_reference",
                                                                    ATTITUDE_REFERENCE_SIZE)
        self.tau_a_input = self.DeclareVectorInputPort("tau_a", 3)
        self._torque = self.tau_a_input.Eval
        reference_prerequisites = {self.all_sources_ticket()}
        if tilt_limit is not None:
            self._limited_state = self.DeclareDiscreteState(3)
            limited_ticket = {self.discrete_state_ticket(self._limited_state)}
            self.tau_a_limited_output = self.DeclareStateOutputPort("tau_a_limited", self._limited_state)
            self._torque = self.tau_a_limited_output.Eval
            reference_prerequisites = {self.discrete_state_ticket(self._state), *limited_ticket,
                                       self.attitude_reference_input.ticket()}
        self.admittance_attitude_reference_output = self.DeclareVectorOutputPort(
            "admittance_attitude_reference", ATTITUDE_REFERENCE_SIZE, self._calc_reference,
            prerequisites_of_calc=reference_prerequisites)
        self.deviation_output = self.DeclareStateOutputPort("deviation", self._state)

    @property
    def admittance_params(self) -> OrientationAdmittanceParams:
        return self._params

    def limited_torque(self, context) -> np.ndarray:
        """tau_lim (3) of the tilt limit (class doc) from the state and inputs in ``context``."""
        p, lim = self._params, self._tilt_limit
        x = context.get_discrete_state().value(self._number)
        tau = np.array(self.tau_a_input.Eval(context), dtype=float)
        _tilt_barrier(self.attitude_reference_input.Eval(context), x, p.inertia, p.damping, p.stiffness,
                      lim.max_tilt_rad, lim.brake_accel_radps2, p.period_s, tau)
        return tau

    def _update(self, context, discrete_state):
        tau = self.tau_a_input.Eval(context) if self._tilt_limit is None else self.limited_torque(context)
        if not zoh_step(self._Ad, context.get_discrete_state().value(self._number), self._Bd, tau,
                        discrete_state.get_mutable_value(self._number)):
            raise ValueError(f"OrientationAdmittance.tau_a = {self.tau_a_input.Eval(context)}: non-finite entry "
                             f"at t = {context.get_time()} s")
        if self._tilt_limit is not None:
            discrete_state.get_mutable_vector(self._limited_state).SetFromVector(tau)

    def reference_from_deviation(self, attitude_reference, e, edot, tau_a) -> np.ndarray:
        """The (15,) admittance attitude reference for deviation (e, e') and torque tau_a (see class doc)."""
        p = self._params
        out = np.empty(15)
        if not _attitude_reference(np.asarray(attitude_reference, dtype=float).reshape(-1),
                                   np.concatenate([e, edot]).astype(float), np.asarray(tau_a, dtype=float),
                                   p.inertia, p.damping, p.stiffness, _MIN_COS_PITCH, out):
            raise ValueError(_singular(out))
        return out

    def _calc_reference(self, context, output):
        _output_attitude_reference(self._params, self.attitude_reference_input.Eval(context),
                                   context.get_discrete_state().value(self._number), self._torque(context), context,
                                   output)


_MIN_COS_PITCH = math.sin(PITCH_SINGULARITY_MARGIN)
_ZYX = euler_axes("ZYX")


def _output_attitude_reference(p: OrientationAdmittanceParams, reference, x, tau, context, output) -> None:
    """Writes the orientation admittance's output for state x and torque tau into ``output``; ValueError at
    the Euler singularity, at the context's time."""
    out = output.get_mutable_value()
    if not _attitude_reference(reference, x, tau, p.inertia, p.damping, p.stiffness, _MIN_COS_PITCH, out):
        raise ValueError(f"{_singular(out)} at t = {context.get_time()} s")


def _singular(reference) -> str:
    return (f"OrientationAdmittance: the reference pitch {reference[1]!r} rad is within "
            f"PITCH_SINGULARITY_MARGIN = {PITCH_SINGULARITY_MARGIN} rad of +-pi/2 (its Euler rates are singular)")


@kernel
def _attitude_reference(ref, x, tau, M, D, S, min_cos_pitch, out):
    """``out`` (15) = [Theta_d + e, Theta_d' + e', Theta_d'' + e'', w_a, w_a'] with M e'' + D e' + S e = tau
    and (w_a, w_a') the body rates of Theta_a (ZYX, :func:`drake_hri.so3.body_rates_into`); False if
    |cos(pitch_a)| < ``min_cos_pitch`` (the Euler singularity)."""
    for i in range(3):
        out[i] = ref[i] + x[i]
        out[3 + i] = ref[3 + i] + x[3 + i]
        out[6 + i] = ref[6 + i] + (tau[i] - D[i] * x[3 + i] - S[i] * x[i]) / M[i]
    body_rates_into(out[0:3], out[3:6], out[6:9], _ZYX, out[9:12], out[12:15])
    return abs(math.cos(out[1])) >= min_cos_pitch


# --------------------------------------------------------------------------------------------------
# The thesis' admittances as parts of a loop's builder, with their update in Drake's C++
# --------------------------------------------------------------------------------------------------
def deviation_derivatives_gain(M, D, S) -> np.ndarray:
    """G (15 x 15) with ``[e, e', e'', e''', e''''] = G [e, e', u, u', u'']`` (rows of 3 per axis) for
    ``M e'' + D e' + S e = u`` and its first two derivatives: the outputs of :class:`Admittance` (without
    a limit) as a linear map of its state and force."""
    G = np.zeros((15, 15))
    for i in range(3):
        e, e1, u, u1, u2 = (np.eye(15)[3 * k + i] for k in range(5))
        e2 = (u - D[i] * e1 - S[i] * e) / M[i]
        e3 = (u1 - D[i] * e2 - S[i] * e1) / M[i]
        e4 = (u2 - D[i] * e3 - S[i] * e2) / M[i]
        for k, row in enumerate((e, e1, e2, e3, e4)):
            G[3 * k + i] = row
    return G


class AdmittanceSystems:
    """:class:`Admittance` without a limit, (3.21) / (6.15), as Drake's C++ systems added to ``builder``
    (names ``<prefix>/...``), not a LeafSystem: the update and the outputs are one ``LinearSystem``.

    ::

        F_a ───────────────┐
        position_reference ┼─► Multiplexer ─u─► LinearSystem ─y─► Demultiplexer ─┬─► admittance_reference (15)
        F_a_derivatives ───┤  [F_a; ref;       x+ = Ad x + Bd F_a                ├─► deviation (6)
          (with_rates)     │   rates; tau_a]   y = [ref + G [x; F_a; rates]; x]  └─► orientation's [e, e'] (6)
        tau_a ─────────────┘  (orientation)                                           (orientation)

    The state x = [e, e'], Ad and Bd are :class:`Admittance`'s (the exact ZOH update at ``period_s``, offset
    0), G is :func:`deviation_derivatives_gain` (the rates' columns are dropped without ``with_rates``:
    unconnected rates mean zero in :class:`Admittance`). Same ports as :class:`Admittance` (``*_input``,
    ``*_output``); the outputs equal its outputs to round-off (the sums run in Eigen's order). A non-finite
    F_a is not refused here: it reaches the controller's input check at its next tick.

    With ``orientation`` (:class:`OrientationAdmittanceParams` of the same period), the same LinearSystem
    also carries the orientation admittance's state and update (block diagonal, so its sums are those of
    :class:`OrientationAdmittanceSystems`' own LinearSystem: the same numbers, with one leaf system and one
    discrete update fewer per tick); ``orientation_carried`` is then (the orientation state's output, the
    torque's input) for :class:`OrientationAdmittanceSystems`' ``carried`` (else None).

    Args:
        builder, prefix: where the systems go, and their names.
        params: the position admittance.
        with_rates: the F_a derivatives are an input.
        orientation: the orientation admittance, carried along (None: none).
    """

    def __init__(self, builder, prefix: str, params: AdmittanceParams = None, *, with_rates: bool = False,
                 orientation: OrientationAdmittanceParams = None):
        from pydrake.systems.primitives import Demultiplexer, LinearSystem, Multiplexer
        p = params or AdmittanceParams()
        Ad, Bd = mass_spring_damper_zoh(p.mass, p.damping, p.stiffness, p.period_s)
        G = deviation_derivatives_gain(p.mass, p.damping, p.stiffness)
        rates = 6 if with_rates else 0
        sizes = [3, POSITION_REFERENCE_SIZE] + ([rates] if rates else [])
        B = np.hstack([Bd, np.zeros((6, POSITION_REFERENCE_SIZE + rates))])
        C = np.vstack([G[:, :6], np.eye(6)])
        D = np.zeros((POSITION_REFERENCE_SIZE + 6, sum(sizes)))
        D[:POSITION_REFERENCE_SIZE, :3] = G[:, 6:9]
        D[:POSITION_REFERENCE_SIZE, 3:3 + POSITION_REFERENCE_SIZE] = np.eye(POSITION_REFERENCE_SIZE)
        if rates:
            D[:POSITION_REFERENCE_SIZE, 3 + POSITION_REFERENCE_SIZE:] = G[:, 9:]
        A, blocks = Ad, [POSITION_REFERENCE_SIZE, 6]
        if orientation is not None:
            if orientation.period_s != p.period_s:
                raise ValueError(f"AdmittanceSystems: orientation.period_s = {orientation.period_s!r} differs from "
                                 f"period_s = {p.period_s!r}; one LinearSystem carries both at one period")
            Ao, Bo = mass_spring_damper_zoh(orientation.inertia, orientation.damping, orientation.stiffness,
                                            p.period_s)
            A = _block_diagonal(Ad, Ao)
            B = _block_diagonal(B, Bo)
            C = _block_diagonal(C, np.eye(6))
            D = _block_diagonal(D, np.zeros((6, 3)))
            sizes.append(3)
            blocks.append(6)
        inputs = builder.AddNamedSystem(f"{prefix}/inputs", Multiplexer(sizes))
        self.system = builder.AddNamedSystem(f"{prefix}/dynamics", LinearSystem(A, B, C, D, p.period_s))
        outputs = builder.AddNamedSystem(f"{prefix}/outputs", Demultiplexer(blocks))
        builder.Connect(inputs.get_output_port(), self.system.get_input_port())
        builder.Connect(self.system.get_output_port(), outputs.get_input_port())
        self.F_a_input = inputs.get_input_port(0)
        self.position_reference_input = inputs.get_input_port(1)
        self.F_a_derivatives_input = inputs.get_input_port(2) if rates else None
        self.admittance_reference_output = outputs.get_output_port(0)
        self.deviation_output = outputs.get_output_port(1)
        self.limit = None
        self.orientation_carried = (None if orientation is None
                                    else (outputs.get_output_port(2), inputs.get_input_port(len(sizes) - 1)))


def _block_diagonal(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    out = np.zeros((a.shape[0] + b.shape[0], a.shape[1] + b.shape[1]))
    out[:a.shape[0], :a.shape[1]] = a
    out[a.shape[0]:, a.shape[1]:] = b
    return out


class InteractionLowPassSystems:
    """:class:`InteractionLowPass`, (3.20), as Drake's C++ systems added to ``builder`` (names ``<prefix>/...``).

    ::

        F_int ─► LinearSystem ─y─► Demultiplexer ─┬─► F_a (size)
                 z+ = A z + B F_int                └─► F_a_derivatives (2 size)
                 y = [F_a; F_a'; w_n^2 (u - F_a) - 2 zeta w_n F_a']

    The state z = [F_a, F_a', u_held] and the update are :class:`InteractionLowPass`'s (its Ad, Bd per
    channel, the input held), the outputs the same numbers (F_a'' to round-off). Same ports as
    :class:`InteractionLowPass`.
    """

    def __init__(self, builder, prefix: str, params: InteractionLowPassParams = None, *, size: int = 3):
        from pydrake.systems.primitives import Demultiplexer, LinearSystem
        _check_size(size, "InteractionLowPassSystems")
        p = params or InteractionLowPassParams()
        wn, zeta, Ad, Bd = _low_pass_zoh(p)
        eye, zero = np.eye(size), np.zeros((size, size))
        A = np.block([[Ad[0, 0] * eye, Ad[0, 1] * eye, zero], [Ad[1, 0] * eye, Ad[1, 1] * eye, zero],
                      [zero, zero, zero]])
        B = np.vstack([Bd[0] * eye, Bd[1] * eye, eye])
        C = np.block([[eye, zero, zero], [zero, eye, zero], [-wn ** 2 * eye, -2.0 * zeta * wn * eye, wn ** 2 * eye]])
        self.system = builder.AddNamedSystem(f"{prefix}/dynamics", LinearSystem(A, B, C, np.zeros((3 * size, size)),
                                                                                  p.period_s))
        outputs = builder.AddNamedSystem(f"{prefix}/outputs", Demultiplexer([size, 2 * size]))
        builder.Connect(self.system.get_output_port(), outputs.get_input_port())
        self.F_int_input = self.system.get_input_port()
        self.F_a_output = outputs.get_output_port(0)
        self.F_a_derivatives_output = outputs.get_output_port(1)


class _AttitudeOfDeviation(LeafSystem):
    """The output of :class:`OrientationAdmittance` from its state given as an input (``deviation``, 6),
    for :class:`OrientationAdmittanceSystems`: inputs ``attitude_reference`` (15), ``deviation`` (6),
    ``tau_a`` (3); output ``admittance_attitude_reference`` (15)."""

    def __init__(self, params: OrientationAdmittanceParams):
        super().__init__()
        from drake_hri.trajectories import ATTITUDE_REFERENCE_SIZE
        self._params = params
        self.attitude_reference_input = self.DeclareVectorInputPort("attitude_reference", ATTITUDE_REFERENCE_SIZE)
        self.deviation_input = self.DeclareVectorInputPort("deviation", 6)
        self.tau_a_input = self.DeclareVectorInputPort("tau_a", 3)
        self.admittance_attitude_reference_output = self.DeclareVectorOutputPort(
            "admittance_attitude_reference", ATTITUDE_REFERENCE_SIZE, self._calc)

    def _calc(self, context, output):
        _output_attitude_reference(self._params, self.attitude_reference_input.Eval(context),
                                   self.deviation_input.Eval(context), self.tau_a_input.Eval(context), context, output)


class OrientationAdmittanceSystems:
    """:class:`OrientationAdmittance` without a tilt limit, (6.16), as systems added to ``builder`` (names
    ``<prefix>/...``): its update in Drake's C++, its (nonlinear) output in one Python callback.

    ::

        tau_a ──┬─► LinearSystem ─x─► deviation (6)
                │   x+ = Ad x + Bd tau_a, y = x │
                │                               ▼
                └────────────────────────► output ─► admittance_attitude_reference (15)
        attitude_reference ──────────────────────┘

    Ad, Bd are :class:`OrientationAdmittance`'s and the output is its kernel on the state; each row of the
    update has at most two products of the state and one of the torque, so Eigen's sums and the kernel's
    agree and both systems give the same numbers. The same ports as :class:`OrientationAdmittance`, but the
    torque is connected with :meth:`connect_tau_a` (it feeds the update and the output).

    ``carried`` = (the state's output, the torque's input) of a LinearSystem that carries this update
    (:class:`AdmittanceSystems` with ``orientation``): the part then adds only its output system.
    """

    def __init__(self, builder, prefix: str, params: OrientationAdmittanceParams = None, *, carried=None):
        from pydrake.systems.primitives import LinearSystem
        p = params or OrientationAdmittanceParams()
        if carried is None:
            Ad, Bd = mass_spring_damper_zoh(p.inertia, p.damping, p.stiffness, p.period_s)
            system = builder.AddNamedSystem(f"{prefix}/dynamics",
                                            LinearSystem(Ad, Bd, np.eye(6), np.zeros((6, 3)), p.period_s))
            carried = system.get_output_port(), system.get_input_port()
        self.deviation_output, self._tau_a_update_input = carried
        self._output = builder.AddNamedSystem(f"{prefix}/output", _AttitudeOfDeviation(p))
        builder.Connect(self.deviation_output, self._output.deviation_input)
        self._builder = builder
        self.attitude_reference_input = self._output.attitude_reference_input
        self.admittance_attitude_reference_output = self._output.admittance_attitude_reference_output

    def connect_tau_a(self, source) -> None:
        """Connects ``source`` (3, N m, B) to the update and to the output."""
        self._builder.Connect(source, self._tau_a_update_input)
        self._builder.Connect(source, self._output.tau_a_input)
