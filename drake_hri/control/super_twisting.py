"""The super-twisting law with gain adaptation of chapter 4 (4.26)-(4.28), reused by chapter 6 (6.32)-(6.34).

Per output channel, in the *virtual-control* space of that output (units of its r-th time derivative);
vectorised over any number of channels and independent of the vehicle. :func:`super_twisting_step` is the
compiled law the controllers call inside their own compiled ticks; :class:`SuperTwistingLaw` wraps it for
use from Python.
"""

from __future__ import annotations

import dataclasses
import math
import typing

import numpy as np

from drake_hri.systems_util import kernel
from drake_hri.validation import all_positive, finite_tuple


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
        freeze_on_saturation: beyond the thesis (default off): alpha holds at a tick whose flown rotor
            command is clipped (the controller's ``saturation`` input, e.g. ``RotorAllocation.saturation``,
            which the station wires). Without it (4.27) grows alpha at omega_alpha sqrt(gamma / 2) while the
            rotors cannot reduce sigma, and the gain wound up in the saturation chatters after it. No effect
            with ``adaptive=False``.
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
    freeze_on_saturation: bool = False

    def __post_init__(self):
        T_e = self.sampling_time_s
        if not (math.isfinite(T_e) and T_e > 0):
            raise ValueError(f"SuperTwistingParams.sampling_time_s = {T_e!r}: must be a finite number > 0")
        if not (math.isfinite(self.alpha_min) and self.alpha_min > 0):
            raise ValueError(f"SuperTwistingParams.alpha_min = {self.alpha_min!r}: must be a finite "
                             "number > 0")
        per_channel = ("omega_alpha", "gamma", "eta", "epsilon", "alpha_initial", "u_m")
        n = len(tuple(self.omega_alpha))
        if n < 1:
            raise ValueError("SuperTwistingParams.omega_alpha = (): needs at least one channel")
        lengths = {name: len(tuple(getattr(self, name))) for name in per_channel
                   if isinstance(getattr(self, name), (list, tuple))}
        if len(set(lengths.values())) > 1:
            raise ValueError("SuperTwistingParams: " + ", ".join(per_channel) + " need one entry per output "
                             "channel each; got " + ", ".join(f"{name} {k}" for name, k in lengths.items()))
        for name in per_channel:
            values = finite_tuple(f"SuperTwistingParams.{name}", getattr(self, name), n)
            all_positive(f"SuperTwistingParams.{name}", values)
            object.__setattr__(self, name, values)
        for name in ("adaptive", "freeze_on_saturation"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"SuperTwistingParams.{name} = {getattr(self, name)!r}: must be true or false")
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


def check_super_twisting(owner: str, params, channels: str) -> None:
    """ValueError unless ``params`` is a :class:`SuperTwistingParams` with one channel per name of
    ``channels`` (e.g. "x, y, z, psi"); ``owner`` names the params class holding it."""
    if not isinstance(params, SuperTwistingParams):
        raise ValueError(f"{owner}.super_twisting = {params!r}: must be SuperTwistingParams")
    needed = len(channels.split(","))
    if params.num_channels != needed:
        raise ValueError(f"{owner}.super_twisting has {params.num_channels} channels: the vehicle needs "
                         f"{needed} ({channels})")


@kernel
def _sign(value):
    """numpy.sign of a finite float."""
    return 1.0 if value > 0.0 else (-1.0 if value < 0.0 else 0.0)


@kernel
def super_twisting_step(sigma, v, alpha, law, w_out, v_out, alpha_out):
    """One sample of (4.26)-(4.28) for every channel (see :class:`SuperTwistingLaw`): writes w, v_next and
    alpha_next. ``law`` is :attr:`SuperTwistingLaw.coefficients`."""
    n = sigma.shape[0]
    T_e, alpha_min, adaptive = law[0], law[1], law[2] != 0.0
    for i in range(n):
        rate, eta, two_eps, u_m = law[3 + i], law[3 + n + i], law[3 + 2 * n + i], law[3 + 3 * n + i]
        s, a = sigma[i], alpha[i]
        sign = _sign(s)
        w = -a * math.sqrt(abs(s)) * sign + v[i]
        v_dot = -w if abs(w) > u_m else -two_eps * a * sign
        w_out[i] = w
        v_out[i] = v[i] + T_e * v_dot
        if adaptive:
            a_dot = rate * _sign(abs(s) - 4.0 * T_e * a) if a > alpha_min else eta
            alpha_out[i] = max(a + T_e * a_dot, alpha_min)
        else:
            alpha_out[i] = a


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
    omega_alpha sqrt(gamma/2) T_e could). With ``adaptive=False`` alpha stays at its initial value; with
    ``freeze_on_saturation`` it stays where it is at a tick the controller reads as saturated
    (:meth:`tick_coefficients`).
    """

    def __init__(self, params: SuperTwistingParams):
        self.params = params
        rate = np.asarray(params.omega_alpha) * np.sqrt(np.asarray(params.gamma) / 2.0)
        #: [T_e, alpha_m, adaptive, omega_alpha sqrt(gamma / 2) (n), eta (n), 2 epsilon (n), u_m (n)]: the
        #: law's numbers as :func:`super_twisting_step` reads them.
        self.coefficients = np.concatenate([[params.sampling_time_s, params.alpha_min, float(params.adaptive)],
                                            rate, params.eta, 2.0 * np.asarray(params.epsilon), params.u_m])
        #: The same law with alpha held (``adaptive`` off): a saturated tick's under ``freeze_on_saturation``.
        self.frozen_coefficients = self.coefficients.copy()
        self.frozen_coefficients[2] = 0.0
        #: Whether a controller of this law reads its rotors' saturation (``freeze_on_saturation`` and adaptive).
        self.freezes = params.freeze_on_saturation and params.adaptive
        self._T_e = params.sampling_time_s

    @property
    def num_channels(self) -> int:
        return self.params.num_channels

    def declare_saturation_input(self, system, num_rotors: int):
        """Declares ``saturation`` (num_rotors flags, nonzero where the flown command is clipped, as
        ``RotorAllocation.saturation`` gives them) on the controller ``system`` when this law
        :attr:`freezes`; returns the port, else None."""
        return system.DeclareVectorInputPort("saturation", num_rotors) if self.freezes else None

    def tick_coefficients(self, saturation_input, context) -> np.ndarray:
        """The coefficients of the tick at ``context``: :attr:`frozen_coefficients` when any flag on
        ``saturation_input`` (from :meth:`declare_saturation_input`; None: the law never freezes) is set."""
        if saturation_input is None:
            return self.coefficients
        if not saturation_input.HasValue(context):
            raise ValueError(f"{saturation_input.get_system().get_name()}: freeze_on_saturation reads the "
                             "'saturation' input, which is not connected: connect the allocation's "
                             "saturation output (RotorAllocation.saturation_output) to it")
        return self.frozen_coefficients if np.any(saturation_input.Eval(context)) else self.coefficients

    def initial_alpha(self) -> np.ndarray:
        return np.asarray(self.params.alpha_initial, dtype=float)

    def boundary_layer(self, alpha) -> np.ndarray:
        """mu = 4 alpha T_e (4.28)."""
        return 4.0 * self._T_e * np.asarray(alpha)

    def step(self, sigma, v, alpha):
        """One sample: returns ``(w, v_next, alpha_next)`` for the current sigma, v and alpha."""
        sigma, v, alpha = (np.ascontiguousarray(a, dtype=float) for a in (sigma, v, alpha))
        w, v_next, alpha_next = np.empty_like(sigma), np.empty_like(sigma), np.empty_like(sigma)
        super_twisting_step(sigma, v, alpha, self.coefficients, w, v_next, alpha_next)
        return w, v_next, alpha_next
