"""Sensors: measurement models that stand in for the thesis' EKF / Vicon / IMU estimates -- StateMeasurement
(a sampled, zero-order-held estimate: one period of delay) and AdditiveNoise (noise without delay) -- and
the sensor ring of push buttons of chapter 3.
"""

from __future__ import annotations

import dataclasses
import math
import typing

import numpy as np
from pydrake.common.value import Value
from pydrake.multibody.plant import ExternallyAppliedSpatialForce
from pydrake.systems.framework import Diagram, DiagramBuilder, LeafSystem
from pydrake.systems.primitives import Adder, ZeroOrderHold

from drake_hri.noise_stream import GaussianStream
from drake_hri.plant import P_W, RPY, STATE_SIZE, V_W, W_B
from drake_hri.so3 import rotation_zyx_into
from drake_hri.systems_util import kernel, prefixed
from drake_hri.validation import is_seed


@dataclasses.dataclass
class MeasurementNoise:
    """Standard deviations of zero-mean Gaussian noise per block of the thesis state.

    Args:
        position_m, attitude_rad, velocity_mps, angular_velocity_radps: per-axis standard deviations,
            each >= 0 (0 = noise-free).
        seed: seed of the generator (runs are reproducible).
    """

    position_m: float = 0.0
    attitude_rad: float = 0.0
    velocity_mps: float = 0.0
    angular_velocity_radps: float = 0.0
    seed: int = 0

    def __post_init__(self):
        for f in ("position_m", "attitude_rad", "velocity_mps", "angular_velocity_radps"):
            v = getattr(self, f)
            if not (np.isfinite(v) and v >= 0):
                raise ValueError(f"MeasurementNoise.{f} = {v!r}: must be a finite number >= 0")

    def std_vector(self) -> np.ndarray:
        std = np.empty(STATE_SIZE)
        std[P_W] = self.position_m
        std[RPY] = self.attitude_rad
        std[V_W] = self.velocity_mps
        std[W_B] = self.angular_velocity_radps
        return std


def _check_seed(owner: str, seed) -> int:
    if not is_seed(seed):
        raise ValueError(f"{owner}.seed = {seed!r}: must be an integer in [0, 2**32 - 1]")
    return int(seed)


class MeasurementSystems:
    """The Drake systems of one noisy measurement, added to a builder: ``n_k = std * w_k``, ``w_k`` ~ N(0, I)
    the draws of Drake's RandomSource seeded with ``RandomGenerator(seed)``, redrawn every ``period_s`` (at
    t = 0 included), from a :class:`~drake_hri.noise_stream.GaussianStream` (an output of time, no update
    event), added to the signal by an Adder, then (``hold``) held by Drake's ZeroOrderHold.

    :class:`StateMeasurement` and :class:`AdditiveNoise` are these systems in a Diagram of their own;
    ``AddVehicleLoop`` adds them to the loop's builder (a nested Diagram adds its own dependency tracking to
    every integrator stage). ``input`` / ``output`` are the measured signal and the measurement. The seed
    is a parameter of the Context (default the constructor's): :meth:`seed_noise` sets it, Drake's
    ``SetRandomContext`` does not change it.

    Args:
        builder: where the systems go, named ``<prefix>/gaussian``, ``/add_noise``, ``/hold`` (no prefix: the
            bare roles).
        std: per-entry standard deviations (n >= 1 finite entries, each >= 0).
        period_s: the redraw (and sampling) period [s], > 0.
        seed: the stream's seed, in [0, 2**32 - 1].
        hold: sample and hold the noisy signal (else: direct feedthrough; see :attr:`holds`).
        owner: the name the errors give.
        noise: a block of a GaussianStream shared with other measurements (:func:`add_measurements`), added
            instead of a stream of this measurement's own; ``std``, ``period_s`` and ``seed`` must be the
            block's.
    """

    def __init__(self, builder: DiagramBuilder, prefix: str, std, period_s: float, seed: int, hold: bool,
                 owner: str, *, noise: "NoiseBlock" = None):
        std = np.asarray(std, dtype=float).reshape(-1)
        if std.size == 0 or not np.all(np.isfinite(std)) or np.any(std < 0):
            raise ValueError(f"{owner}.std = {std.tolist()}: needs >= 1 finite entries, each >= 0")
        if not (np.isfinite(period_s) and period_s > 0):
            raise ValueError(f"{owner}.period_s = {period_s!r}: must be > 0")
        self._seed = _check_seed(owner, seed)
        self._owner = owner
        self.period_s = period_s
        name = prefixed(prefix)
        self._source = self._adder = self._hold = None
        self._block = 0
        if noise is not None or not hold or np.any(std > 0):
            if noise is None:
                self._source = builder.AddNamedSystem(name("gaussian"), GaussianStream(std, period_s, self._seed))
                draws = self._source.y_output
            else:
                self._source, self._block, draws = noise
            self._adder = builder.AddNamedSystem(name("add_noise"), Adder(2, std.size))
            builder.Connect(draws, self._adder.get_input_port(1))
            self.input, self.output = self._adder.get_input_port(0), self._adder.get_output_port()
        if hold:
            self._hold = builder.AddNamedSystem(name("hold"), ZeroOrderHold(period_s, std.size))
            if self._adder is None:
                self.input = self._hold.get_input_port()
            else:
                builder.Connect(self._adder.get_output_port(), self._hold.get_input_port())
            self.output = self._hold.get_output_port()

    @property
    def holds(self) -> bool:
        """Whether the measurement is sampled and held (a StateMeasurement's) rather than fed through."""
        return self._hold is not None

    @property
    def noise_free_hold(self) -> bool:
        """Whether it is Drake's ZeroOrderHold of its input alone (no noise: every std 0): a sample of the
        signal itself, which another reader of the same sample may share."""
        return self._hold is not None and self._adder is None

    def seed_noise(self, root_context, seed: int = None) -> None:
        """Restarts the noise stream in ``root_context`` from ``seed`` (default the constructor's): the same
        seed gives the same sequence in every diagram, context and process."""
        if self._source is None:
            return
        seed = self._seed if seed is None else _check_seed(self._owner, seed)
        self._source.set_seed(self._source.GetMyMutableContextFromRoot(root_context), seed, self._block)

    def latch_initial_sample(self, root_context) -> None:
        """Sets the hold in ``root_context`` to the input plus noise draw 0 (as a RandomSource would show it
        before its update at t = 0): the initialization sample (:class:`StateMeasurement`). Call it after
        setting the state upstream and :meth:`seed_noise`, before ``Simulator.Initialize``."""
        if not self.holds:
            raise ValueError(f"{self._owner}: a measurement without a hold has no initialization sample to latch")
        context = self._hold.GetMyMutableContextFromRoot(root_context)
        if self._source is None:
            self._hold.SetVectorState(context, self._hold.get_input_port().Eval(context))
            return
        x = self._adder.get_input_port(0).Eval(self._adder.GetMyContextFromRoot(root_context))
        self._hold.SetVectorState(context, x + self._source.draw(self._source.GetMyContextFromRoot(root_context), 0,
                                                                 self._block))


class _MeasurementDiagram(Diagram):
    """A Diagram of :class:`MeasurementSystems` (``self._systems``)."""

    def seed_noise(self, root_context, seed: int = None) -> None:
        """:meth:`MeasurementSystems.seed_noise`."""
        self._systems.seed_noise(root_context, seed)


class NoiseBlock(typing.NamedTuple):
    """One measurement's rows of a shared :class:`~drake_hri.noise_stream.GaussianStream`."""

    stream: GaussianStream
    block: int
    output: typing.Any  # the output port of its rows


def add_measurements(builder: DiagramBuilder, period_s: float, parts) -> typing.List[MeasurementSystems]:
    """Noisy measurements sampled together every ``period_s``, as :class:`MeasurementSystems` with one
    :class:`~drake_hri.noise_stream.GaussianStream` between them: one block per measurement, each its own
    seeded stream, so each draws what a stream of its own would draw, for one Python output per sample
    instead of one each. A Demultiplexer hands each measurement its rows::

        GaussianStream ─► Demultiplexer ─┬─► Adder (measurement 0) ─► ...
                                         └─► Adder (measurement 1) ─► ...

    ``parts``: ``(prefix, std, seed, hold, owner)`` per measurement, as :class:`MeasurementSystems` takes
    them; the stream and the Demultiplexer are named after the first (``<prefix>/gaussian``, ``/split``)."""
    from pydrake.systems.primitives import Demultiplexer
    parts = list(parts)
    if len(parts) == 1:
        prefix, std, seed, hold, owner = parts[0]
        return [MeasurementSystems(builder, prefix, std, period_s, seed, hold, owner)]
    stds = [np.asarray(std, dtype=float).reshape(-1) for _, std, _, _, _ in parts]
    seeds = [_check_seed(owner, seed) for _, _, seed, _, owner in parts]
    name = prefixed(parts[0][0])
    stream = builder.AddNamedSystem(name("gaussian"), GaussianStream(
        stds[0], period_s, seeds[0], more=list(zip(stds[1:], seeds[1:]))))
    split = builder.AddNamedSystem(name("split"), Demultiplexer([std.size for std in stds]))
    builder.Connect(stream.y_output, split.get_input_port())
    return [MeasurementSystems(builder, prefix, std, period_s, seed, hold, owner,
                               noise=NoiseBlock(stream, b, split.get_output_port(b)))
            for b, (prefix, std, seed, hold, owner) in enumerate(parts)]


class StateMeasurement(_MeasurementDiagram):
    """Samples the thesis state every ``period_s`` and adds seeded Gaussian noise (zero-order hold).

    .. pydrake_system::

        name: StateMeasurement
        input_ports:
        - x
        output_ports:
        - x_measured

    ``x`` (12) thesis state; ``x_measured`` (12) the last sample plus noise, held between samples (no
    direct feedthrough). A sample is taken at initialization and every ``period_s`` from t = 0, so a
    controller updating at the same instants reads at t_k the sample of t_{k-1} (at t = 0, the
    initialization sample). Inside: GaussianStream -> Adder(x, n) -> Drake's ZeroOrderHold (noise-free,
    only the hold); the stream shows draw k + 1 from the instant k T on, so each sample carries a fresh draw,
    and the initialization sample draw 0 (as a RandomSource would, before its update at t = 0).

    Drake's ZeroOrderHold does not sample at initialization: the initialization sample is
    :meth:`latch_initial_sample`, which whoever sets up a context must call once the state upstream of
    ``x`` (the plant) and the noise (:meth:`seed_noise`) are set and before ``Simulator.Initialize``
    (``VehicleLoop.set_initial_state`` does, for the station's measurements). A standalone user calls::

        set_thesis_state(...); meas.seed_noise(root_context)  # if noisy
        meas.latch_initial_sample(root_context)
        simulator.Initialize()

    Without it the hold starts at zero and a controller reads x_measured = 0 at t = 0.

    Args:
        period_s: sampling period [s], > 0.
        noise: MeasurementNoise (default noise-free); its ``seed`` is the stream's seed, in [0, 2**32 - 1].
    """

    def __init__(self, period_s: float, noise: MeasurementNoise = None):
        super().__init__()
        noise = noise or MeasurementNoise()
        builder = DiagramBuilder()
        self._systems = MeasurementSystems(builder, "", noise.std_vector(), period_s, noise.seed, hold=True,
                                           owner="StateMeasurement")
        self.period_s = period_s
        builder.ExportInput(self._systems.input, "x")
        builder.ExportOutput(self._systems.output, "x_measured")
        builder.BuildInto(self)
        self.x_input = self.get_input_port(0)
        self.x_measured_output = self.get_output_port(0)

    def latch_initial_sample(self, root_context) -> None:
        """:meth:`MeasurementSystems.latch_initial_sample` (class doc)."""
        self._systems.latch_initial_sample(root_context)


class AdditiveNoise(_MeasurementDiagram):
    """Adds seeded Gaussian noise, redrawn every ``period_s``, to a signal: ``y(t) = u(t) + n_k``.

    .. pydrake_system::

        name: AdditiveNoise
        input_ports:
        - u
        output_ports:
        - y

    ``u`` and ``y`` have the size of ``std`` and the units and frame of the signal. ``n_k = std * w_k`` with
    ``w_k`` ~ N(0, I) the draws of Drake's RandomSource, held between draws and redrawn every ``period_s``
    from t = 0 (a GaussianStream and an Adder): a controller updating at t_k reads the draw of t_k, as it
    would from a RandomSource (which redraws in an unrestricted update, before the discrete updates of the
    same instant). Direct feedthrough from ``u``: a discrete
    controller that samples ``y`` at t_k gets ``u(t_k)`` plus noise with no sample of delay
    (StateMeasurement's zero-order hold delivers the sample of t_{k-1} to a controller updating at the same
    instants; at 2-3 m/s that lag alone is a 2-3 mm tracking error). Another seed for a context:
    :meth:`seed_noise`.

    Args:
        std: per-entry standard deviations (>= 0), e.g. ``MeasurementNoise.std_vector()``.
        period_s: redraw period [s], > 0 (the controller's T_e).
        seed: the stream's seed, in [0, 2**32 - 1].
    """

    def __init__(self, std, period_s: float, seed: int = 0):
        super().__init__()
        builder = DiagramBuilder()
        self._systems = MeasurementSystems(builder, "", std, period_s, seed, hold=False, owner="AdditiveNoise")
        self.period_s = period_s
        builder.ExportInput(self._systems.input, "u")
        builder.ExportOutput(self._systems.output, "y")
        builder.BuildInto(self)
        self.u_input = self.get_input_port(0)
        self.y_output = self.get_output_port(0)


# --------------------------------------------------------------------------------------------------
# Chapter 3: contact sensors (push buttons) and the sensor ring
# --------------------------------------------------------------------------------------------------
_RING_TOLERANCE = 1e-9  # relative tolerance [-] of the coplanar-ring checks


@dataclasses.dataclass(frozen=True)
class ContactSensorLayout:
    """Points of contact s_1..s_n with their inward surface normals and activation threshold (sec 3.2.3).

    Each sensor is a 1-bit force sensor (a push button, (3.5)): it reads 1 when the force it carries along
    its inward normal n_i exceeds ``activation_threshold_N`` (F_sa, which the thesis does not print; the
    default 0.1 N is this library's choice, see docs/deviations.md).

    Args:
        positions_B_m: p_si, one (x, y, z) per sensor, body frame B [m]; at least one sensor.
        normals_B: n_i, one unit vector per sensor pointing into the vehicle, B [-] (|n_i| = 1 within 1e-6).
        activation_threshold_N: F_sa [N], > 0.
    """

    positions_B_m: typing.Tuple[typing.Tuple[float, float, float], ...]
    normals_B: typing.Tuple[typing.Tuple[float, float, float], ...]
    activation_threshold_N: float = 0.1

    def __post_init__(self):
        positions = np.asarray(self.positions_B_m, dtype=float)
        normals = np.asarray(self.normals_B, dtype=float)
        if positions.ndim != 2 or positions.shape[0] < 1 or positions.shape[1] != 3:
            raise ValueError(f"ContactSensorLayout.positions_B_m = {self.positions_B_m!r}: need at least 1 "
                             "sensor, each an (x, y, z) point")
        if normals.shape != positions.shape:
            raise ValueError(f"ContactSensorLayout.normals_B = {self.normals_B!r}: need one (x, y, z) normal "
                             f"per sensor ({positions.shape[0]})")
        for name, arr in (("positions_B_m", positions), ("normals_B", normals)):
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"ContactSensorLayout.{name} = {arr.tolist()}: every entry must be finite")
        norms = np.linalg.norm(normals, axis=1)
        bad = np.flatnonzero(np.abs(norms - 1.0) > 1e-6)
        if bad.size:
            raise ValueError(f"ContactSensorLayout.normals_B[{bad[0]}] = {normals[bad[0]].tolist()}: must be a "
                             f"unit vector (norm {norms[bad[0]]:.6g})")
        threshold = float(self.activation_threshold_N)
        if not (np.isfinite(threshold) and threshold > 0):
            raise ValueError(f"ContactSensorLayout.activation_threshold_N = {self.activation_threshold_N!r}: "
                             "must be finite and > 0 N")
        object.__setattr__(self, "positions_B_m", tuple(tuple(float(v) for v in p) for p in positions))
        object.__setattr__(self, "normals_B", tuple(tuple(float(v) for v in n) for n in normals))
        object.__setattr__(self, "activation_threshold_N", threshold)

    @classmethod
    def ring(cls, *, radius_m: float = 0.34, num_sensors: int = 8,
             activation_threshold_N: float = 0.1) -> "ContactSensorLayout":
        """The ring of sec 3.4: p_si = Rz(2 pi (i-1)/n) L e1, n_i = -Rz(2 pi (i-1)/n) e1 (n = 8: 45 deg apart)."""
        if not (isinstance(num_sensors, (int, np.integer)) and num_sensors >= 1):
            raise ValueError(f"ContactSensorLayout.ring num_sensors = {num_sensors!r}: need an integer >= 1")
        if not (np.isfinite(radius_m) and radius_m > 0):
            raise ValueError(f"ContactSensorLayout.ring radius_m = {radius_m!r}: must be finite and > 0 m")
        angles = 2.0 * np.pi * np.arange(num_sensors) / num_sensors
        e_r = np.column_stack([np.cos(angles), np.sin(angles), np.zeros(num_sensors)])
        return cls(positions_B_m=tuple(map(tuple, radius_m * e_r)), normals_B=tuple(map(tuple, -e_r)),
                   activation_threshold_N=activation_threshold_N)

    @property
    def num_sensors(self) -> int:
        return len(self.positions_B_m)

    @property
    def positions(self) -> np.ndarray:
        """(n, 3) sensor points in B [m]."""
        return np.array(self.positions_B_m)

    @property
    def normals(self) -> np.ndarray:
        """(n, 3) inward unit normals in B."""
        return np.array(self.normals_B)

    def planar_ring(self) -> typing.Tuple[float, np.ndarray]:
        """(L, angles) of a layout whose sensors sit on one ring in the x_B-y_B plane through the centre of
        mass with radial inward normals (the hardware of sec 3.4); ValueError naming the first sensor that
        is off the ring plane, off the radius or not facing the centre. Angles in [0, 2 pi), rad."""
        p = self.positions
        radius = float(np.linalg.norm(p[0, :2]))
        tol = _RING_TOLERANCE * max(radius, 1.0)
        for i, (pi, ni) in enumerate(zip(p, self.normals)):
            if abs(pi[2]) > tol:
                raise ValueError(f"ContactSensorLayout.positions_B_m[{i}] = {pi.tolist()}: off the ring plane "
                                 "z_B = 0 (the sensor-ring model assumes coplanar sensors)")
            r_i = float(np.linalg.norm(pi[:2]))
            if not r_i > tol or abs(r_i - radius) > tol:
                raise ValueError(f"ContactSensorLayout.positions_B_m[{i}] = {pi.tolist()}: at radius {r_i:.6g} m, "
                                 f"the ring has radius {radius:.6g} m")
            if np.linalg.norm(ni + pi / r_i) > 1e-6:
                raise ValueError(f"ContactSensorLayout.normals_B[{i}] = {ni.tolist()}: the ring model needs the "
                                 f"inward radial normal {(-pi / r_i).tolist()}")
        return radius, np.mod(np.arctan2(p[:, 1], p[:, 0]), 2.0 * np.pi)


@kernel
def _lever_loads(points_B, forces_B, radius, angles, index, loads):
    """Adds to ``loads`` (n) the loads of the contacts ``forces_B[k]`` at ``points_B[k]`` (both in B) by the
    lever rule of :class:`SensorRing` (its docstring); ``angles`` (n) are the buttons' angles in ascending
    order in [0, 2 pi), ``index`` their sensor numbers (0-based)."""
    tol = 1e-3 * radius
    n = angles.shape[0]
    for c in range(points_B.shape[0]):
        p0, p1 = points_B[c, 0], points_B[c, 1]
        r = math.hypot(p0, p1)
        if abs(points_B[c, 2]) > tol or abs(r - radius) > tol:
            continue
        f_r = -(forces_B[c, 0] * p0 + forces_B[c, 1] * p1) / r
        if f_r <= 0.0:
            continue
        theta = math.atan2(p1, p0) % (2.0 * math.pi)
        j = -1  # the last button at or before theta
        while j + 1 < n and angles[j + 1] <= theta:
            j += 1
        if j < 0:  # before the first button: between the last one and the first, across 2 pi
            j, lo, hi = n - 1, angles[n - 1] - 2.0 * math.pi, angles[0]
        elif j == n - 1:  # after the last button
            lo, hi = angles[n - 1], angles[0] + 2.0 * math.pi
        else:
            lo, hi = angles[j], angles[j + 1]
        s = 0.0 if n == 1 else (theta - lo) / (hi - lo)
        loads[index[j]] += f_r * (1.0 - s)
        loads[index[(j + 1) % n]] += f_r * s


@kernel
def _ring_loads(rpy, points_B, forces_W, R, forces_B, radius, angles, index, loads):
    """``loads`` = :func:`_lever_loads` of the contact forces ``forces_W`` (in W) rotated into B at the
    attitude ``rpy`` (R_BW = R_WB^T, R_WB as Drake's RollPitchYaw); R and forces_B are scratch."""
    rotation_zyx_into(rpy, R)
    for c in range(forces_W.shape[0]):
        for i in range(3):
            forces_B[c, i] = R[0, i] * forces_W[c, 0] + R[1, i] * forces_W[c, 1] + R[2, i] * forces_W[c, 2]
    loads[:] = 0.0
    _lever_loads(points_B, forces_B, radius, angles, index, loads)


@kernel
def _buttons(loads, threshold, override, out):
    """``out[i]`` = 1.0 where button i's load exceeds ``threshold`` or ``override[i] > 0.5``, else 0.0."""
    for i in range(loads.shape[0]):
        out[i] = 1.0 if loads[i] > threshold or override[i] > 0.5 else 0.0


class SensorRing(LeafSystem):
    """The interaction ring of sec 3.4: n push buttons under a rigid ring, read as 1-bit force sensors (3.5).

    .. pydrake_system::

        name: SensorRing
        input_ports:
        - x
        - contact_forces
        - buttons_override
        output_ports:
        - buttons
        - button_loads_N

    Model. A contact force F (the ExternallyAppliedSpatialForce the plant receives) applied at a ring point
    at angle theta (|p_xy| = L, z = 0 in B) loads the ring with its inward radial component
    ``f_r = -F_B . e_r(theta)``. The ring rests on the buttons, so for ``f_r > 0`` the two buttons around
    theta share it by the lever rule (button j at theta_j gets ``f_r (1 - s)``, button j + 1 ``f_r s`` with
    ``s = (theta - theta_j) / (theta_{j+1} - theta_j)``): a push next to a button loads that button, a push
    between two buttons loads both. Outward pulls (``f_r <= 0``) lift the ring off the buttons, tangential
    and vertical components are not sensed. Loads of several contacts add. Button i reads 1 when its load
    exceeds F_sa (``activation_threshold_N``) or when ``buttons_override[i] > 0.5``.

    Ports:

    * ``x`` (12): thesis state, for R_WB (the contact forces are given in W).
    * ``contact_forces`` (optional): list of ExternallyAppliedSpatialForce (e.g. :class:`HumanContact`'s);
      forces whose point is not on the ring (tolerance 1e-3 L) are ignored; unconnected means none.
    * ``buttons_override`` (n, optional): presses independent of any force (hardware-in-the-loop test of
      sec 3.7); unconnected means none.
    * ``buttons`` (n): 1.0 active, 0.0 inactive, sensor order s_1..s_n.
    * ``button_loads_N`` (n): the normal load each button carries [N].

    Direct feedthrough from every input, no state: the estimator samples it at its own period.

    Args:
        layout: the sensors; must be a planar ring (:meth:`ContactSensorLayout.planar_ring`).
    """

    def __init__(self, layout: ContactSensorLayout):
        super().__init__()
        self._layout = layout
        self._radius, angles = layout.planar_ring()
        n = layout.num_sensors
        order = np.argsort(angles)
        self._sorted_angles = angles[order]
        self._sorted_index = order
        self._threshold = layout.activation_threshold_N
        self._loads, self._no_override = np.zeros(n), np.zeros(n)
        self._points, self._forces_W, self._forces_B = (np.empty((4, 3)) for _ in range(3))  # contacts
        self._R = np.empty((3, 3))
        self.x_input = self.DeclareVectorInputPort("x", STATE_SIZE)
        self.contact_forces_input = self.DeclareAbstractInputPort(
            "contact_forces", Value[list[ExternallyAppliedSpatialForce]]())
        self.buttons_override_input = self.DeclareVectorInputPort("buttons_override", n)
        self.buttons_output = self.DeclareVectorOutputPort("buttons", n, self._calc_buttons)
        self.button_loads_output = self.DeclareVectorOutputPort("button_loads_N", n, self._calc_loads)

    @property
    def layout(self) -> ContactSensorLayout:
        return self._layout

    def button_loads(self, contacts_B) -> np.ndarray:
        """Normal loads [N] of the buttons for contacts given as (p_B (3), F_B (3)) pairs in B."""
        loads = np.zeros(self._layout.num_sensors)
        points = np.array([p for p, _ in contacts_B], dtype=float).reshape(-1, 3)
        forces = np.array([f for _, f in contacts_B], dtype=float).reshape(-1, 3)
        _lever_loads(points, forces, self._radius, self._sorted_angles, self._sorted_index, loads)
        return loads

    def _contact_loads(self, context) -> np.ndarray:
        """The buttons' loads of the contact forces (a buffer, overwritten by the next call): the force
        list read into arrays, the rotation into B and the lever rule in one kernel."""
        forces = self.contact_forces_input.Eval(context) if self.contact_forces_input.HasValue(context) else ()
        if not forces:
            self._loads[:] = 0.0  # no contact (most ticks): no attitude needed
            return self._loads
        m = len(forces)
        if m > self._points.shape[0]:
            self._points, self._forces_W, self._forces_B = (np.empty((2 * m, 3)) for _ in range(3))
        for k, F in enumerate(forces):
            self._points[k] = F.p_BoBq_B
            self._forces_W[k] = F.F_Bq_W.translational()
        _ring_loads(self.x_input.Eval(context)[RPY], self._points[:m], self._forces_W[:m], self._R,
                    self._forces_B[:m], self._radius, self._sorted_angles, self._sorted_index, self._loads)
        return self._loads

    def _calc_loads(self, context, output):
        output.SetFromVector(self._contact_loads(context))

    def _calc_buttons(self, context, output):
        override = (self.buttons_override_input.Eval(context) if self.buttons_override_input.HasValue(context)
                    else self._no_override)
        _buttons(self._contact_loads(context), self._threshold, override, output.get_mutable_value())
