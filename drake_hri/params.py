"""Vehicle parameters: frozen, validated dataclasses with the thesis' tables as named presets.

A multirotor is a rigid body (mass, inertia about the centre of mass in the body frame B) carrying n >= 4
rotors. Rotor i sits at ``p_i = Rz(lambda_i) [L_i, 0, 0]`` (5.1) with axis frame
``R_BPi = Rz(lambda_i) Rx(alpha_i) Ry(beta_i)`` (5.2). With ``u_i = omega_i^2`` (5.11) it produces the thrust
``k_f u_i`` along ``z_Pi`` (5.5) and the drag torque ``spin_i k_m u_i`` about ``z_Pi`` (5.7).

Presets (class methods of :class:`MultirotorParams`):

============================  =========================================================================
``thesis_table_2_1()``        MK-Quadro of chapter 2 (m = 1 kg); table 2.1 prints no arm length, the same
                              airframe's l = 0.315 m of table 3.1 is used.
``thesis_table_3_1()``        MK-Quadro with the interaction ring of chapter 3 (m = 1.5 kg, L = 0.34 m).
``thesis_table_4_1()``        quadrotor of chapter 4 (m = 2.6 kg, l = 0.215 m).
``thesis_table_5_2()``        tilted-propeller hexarotor prototype of chapter 5.
``thesis_table_6_1()``        fully actuated hexarotor of chapter 6.
============================  =========================================================================

Quadrotors use the layout and signs of (2.16): rotor 1 on +x, 2 on -y, 3 on -x, 4 on +y, drag sign
(-1)^i. Hexarotors use the thesis' configuration (b) of table 5.1: ``lambda_i = (i-1) pi/3``,
``alpha_i = +alpha, -alpha, ...``, ``beta_i = +beta, -beta, ...``, drag sign (-1)^i (5.7).

The thesis prints no rotor speed limits. Presets bound ``u_i`` to ``[0, u_max]`` with ``u_max`` giving each
rotor three times its share of the weight (thrust-to-weight 3 with all rotors vertical); see
docs/deviations.md.

YAML: :func:`load_dataclass` / :func:`save_dataclass` read and write any of these dataclasses through
``pydrake.common.yaml``; unknown and missing keys are errors.
"""

from __future__ import annotations

import dataclasses
import math
import pathlib
import typing

import numpy as np
from pydrake.common.yaml import yaml_dump_typed, yaml_load_typed

from drake_hri.validation import finite, non_negative, positive, refuse_repeated_keys, vector

GRAVITY = 9.81  # m/s^2, the value of every table in the thesis.


# --------------------------------------------------------------------------------------------------
# Rotor and vehicle
# --------------------------------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class RotorParams:
    """One motor-propeller pair (thesis 5.1, 5.2, 5.5, 5.7).

    Args:
        arm_angle_rad: lambda_i, direction of the arm in the body x-y plane [rad].
        arm_length_m: L_i, distance from the centre of mass to the rotor centre [m], > 0.
        alpha_rad: tilt about the arm, alpha_i [rad], |alpha| < pi/2.
        beta_rad: tilt about the rotated y axis, beta_i [rad], |beta| < pi/2.
        spin: drag-torque sign s_i (+1 or -1): drag torque is ``spin * k_m * u`` about the rotor axis.
        k_f: thrust coefficient [N / (rad/s)^2], > 0.
        k_m: drag coefficient [N m / (rad/s)^2], >= 0.
        u_min: lower bound of u = omega^2 [(rad/s)^2]. Physical rotors need u_min >= 0; a negative value
            lifts the bound to reproduce thesis simulations that let u go negative (sec 5.5).
        u_max: upper bound of u [(rad/s)^2], > u_min.
    """

    arm_angle_rad: float
    arm_length_m: float
    alpha_rad: float
    beta_rad: float
    spin: int
    k_f: float
    k_m: float
    u_min: float
    u_max: float

    def __post_init__(self):
        for f in dataclasses.fields(self):
            finite(getattr(self, f.name), f"RotorParams.{f.name}")
        positive(self.arm_length_m, "RotorParams.arm_length_m")
        for name in ("alpha_rad", "beta_rad"):
            value = getattr(self, name)
            if not abs(value) < math.pi / 2:
                raise ValueError(f"RotorParams.{name} = {value!r}: must lie in (-pi/2, pi/2)")
        if self.spin not in (-1, 1):
            raise ValueError(f"RotorParams.spin = {self.spin!r}: must be +1 or -1")
        positive(self.k_f, "RotorParams.k_f")
        non_negative(self.k_m, "RotorParams.k_m")
        if not self.u_max > self.u_min:
            raise ValueError(
                f"RotorParams.u_max = {self.u_max!r}: must be > u_min = {self.u_min!r}")
        if not self.u_max > 0:
            raise ValueError(f"RotorParams.u_max = {self.u_max!r}: must be > 0")


@dataclasses.dataclass(frozen=True)
class MultirotorParams:
    """A rigid multirotor: mass, inertia and n >= 4 rotors.

    Args:
        name: label used in diagrams and Meshcat paths.
        mass_kg: m [kg], > 0.
        inertia_kgm2: rotational inertia about the centre of mass in B, as
            ``[Ixx, Iyy, Izz, Ixy, Ixz, Iyz]`` [kg m^2]; the matrix must be positive definite and satisfy
            the triangle inequality of a physical body.
        rotors: one :class:`RotorParams` per rotor, n >= 4.
        ring_radius_m: radius L of the interaction ring of chapter 3 [m]; 0 for none.
        gravity_mps2: g [m/s^2], > 0.
    """

    name: str
    mass_kg: float
    inertia_kgm2: typing.Tuple[float, float, float, float, float, float]
    rotors: typing.Tuple[RotorParams, ...]
    ring_radius_m: float = 0.0
    gravity_mps2: float = GRAVITY

    def __post_init__(self):
        # Lists from YAML become tuples so that the dataclass stays hashable and immutable.
        object.__setattr__(self, "inertia_kgm2", tuple(float(v) for v in self.inertia_kgm2))
        object.__setattr__(self, "rotors", tuple(self.rotors))
        if not self.name:
            raise ValueError("MultirotorParams.name = '': must be a non-empty string")
        positive(self.mass_kg, "MultirotorParams.mass_kg")
        positive(self.gravity_mps2, "MultirotorParams.gravity_mps2")
        non_negative(self.ring_radius_m, "MultirotorParams.ring_radius_m")
        vector(self.inertia_kgm2, 6, "MultirotorParams.inertia_kgm2 [Ixx, Iyy, Izz, Ixy, Ixz, Iyz]")
        eig = np.linalg.eigvalsh(self.inertia_matrix)
        if not eig[0] > 0:
            raise ValueError(
                f"MultirotorParams.inertia_kgm2 = {self.inertia_kgm2!r}: the inertia matrix must be "
                f"positive definite (smallest eigenvalue {eig[0]:.3g})")
        if not eig[0] + eig[1] >= eig[2] * (1 - 1e-12):
            raise ValueError(
                f"MultirotorParams.inertia_kgm2 = {self.inertia_kgm2!r}: principal moments {eig} "
                "violate the triangle inequality of a rigid body")
        if len(self.rotors) < 4:
            raise ValueError(
                f"MultirotorParams.rotors has {len(self.rotors)} entries: need at least 4")
        for i, rotor in enumerate(self.rotors):
            if not isinstance(rotor, RotorParams):
                raise ValueError(f"MultirotorParams.rotors[{i}] = {rotor!r}: must be RotorParams")

    # ---------------------------------------------------------------------------------------------
    @property
    def num_rotors(self) -> int:
        return len(self.rotors)

    @property
    def inertia_matrix(self) -> np.ndarray:
        """3x3 inertia about the centre of mass, in B [kg m^2]."""
        ixx, iyy, izz, ixy, ixz, iyz = self.inertia_kgm2
        return np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])

    @property
    def weight_N(self) -> float:
        return self.mass_kg * self.gravity_mps2

    @property
    def u_min(self) -> np.ndarray:
        return np.array([r.u_min for r in self.rotors])

    @property
    def u_max(self) -> np.ndarray:
        return np.array([r.u_max for r in self.rotors])

    def with_tilts(self, alpha_rad, beta_rad) -> "MultirotorParams":
        """A copy with per-rotor tilts (sequences of length n, or scalars broadcast to every rotor)."""
        n = self.num_rotors
        alpha = np.broadcast_to(np.asarray(alpha_rad, dtype=float), (n,))
        beta = np.broadcast_to(np.asarray(beta_rad, dtype=float), (n,))
        rotors = tuple(dataclasses.replace(r, alpha_rad=float(a), beta_rad=float(b))
                       for r, a, b in zip(self.rotors, alpha, beta))
        return dataclasses.replace(self, rotors=rotors)

    def with_rotor_bounds(self, u_min=None, u_max=None) -> "MultirotorParams":
        """A copy with other rotor bounds (scalars or length-n sequences; None keeps the value)."""
        n = self.num_rotors
        lo = self.u_min if u_min is None else np.broadcast_to(np.asarray(u_min, float), (n,))
        hi = self.u_max if u_max is None else np.broadcast_to(np.asarray(u_max, float), (n,))
        rotors = tuple(dataclasses.replace(r, u_min=float(a), u_max=float(b))
                       for r, a, b in zip(self.rotors, lo, hi))
        return dataclasses.replace(self, rotors=rotors)

    # ---------------------------------------------------------------------------------------------
    # Builders for the two layouts of the thesis
    # ---------------------------------------------------------------------------------------------
    @classmethod
    def quadrotor(cls, *, name: str, mass_kg: float, inertia_diag, arm_length_m: float,
                  k_f: float, k_m: float, thrust_to_weight: float = 3.0,
                  ring_radius_m: float = 0.0) -> "MultirotorParams":
        """A '+' quadrotor with the rotor numbering and signs of (2.16).

        tau_x = k_f l (u4 - u2), tau_y = k_f l (u3 - u1), tau_z = k_m (u2 + u4 - u1 - u3): rotor 1 on +x,
        rotor 2 on -y, rotor 3 on -x, rotor 4 on +y; drag sign (-1)^i.
        """
        positive(thrust_to_weight, "thrust_to_weight")
        u_max = thrust_to_weight * mass_kg * GRAVITY / (4 * k_f)
        rotors = tuple(
            RotorParams(arm_angle_rad=-(i - 1) * math.pi / 2, arm_length_m=arm_length_m,
                        alpha_rad=0.0, beta_rad=0.0, spin=(-1) ** i, k_f=k_f, k_m=k_m,
                        u_min=0.0, u_max=u_max)
            for i in range(1, 5))
        ixx, iyy, izz = inertia_diag
        return cls(name=name, mass_kg=mass_kg, inertia_kgm2=(ixx, iyy, izz, 0.0, 0.0, 0.0),
                   rotors=rotors, ring_radius_m=ring_radius_m)

    @classmethod
    def hexarotor(cls, *, name: str, mass_kg: float, inertia_diag, arm_length_m: float,
                  k_f: float, k_m: float, alpha_rad: float, beta_rad: float,
                  alpha_signs=(1, -1, 1, -1, 1, -1), beta_signs=(1, -1, 1, -1, 1, -1),
                  thrust_to_weight: float = 3.0, ring_radius_m: float = 0.0) -> "MultirotorParams":
        """A tilted-propeller hexarotor (5.1, 5.2, 5.24, 5.25): lambda_i = (i-1) pi/3, drag sign (-1)^i.

        The default sign patterns are the thesis' configuration (b): alpha and beta both alternating.
        """
        positive(thrust_to_weight, "thrust_to_weight")
        u_max = thrust_to_weight * mass_kg * GRAVITY / (6 * k_f)
        rotors = tuple(
            RotorParams(arm_angle_rad=(i - 1) * math.pi / 3, arm_length_m=arm_length_m,
                        alpha_rad=sa * alpha_rad, beta_rad=sb * beta_rad, spin=(-1) ** i,
                        k_f=k_f, k_m=k_m, u_min=0.0, u_max=u_max)
            for i, sa, sb in zip(range(1, 7), alpha_signs, beta_signs))
        ixx, iyy, izz = inertia_diag
        return cls(name=name, mass_kg=mass_kg, inertia_kgm2=(ixx, iyy, izz, 0.0, 0.0, 0.0),
                   rotors=rotors, ring_radius_m=ring_radius_m)

    # ---------------------------------------------------------------------------------------------
    # Thesis tables
    # ---------------------------------------------------------------------------------------------
    @classmethod
    def thesis_table_2_1(cls) -> "MultirotorParams":
        """MK-Quadro, table 2.1 (arm length from table 3.1: table 2.1 prints none)."""
        return cls.quadrotor(name="quadrotor_table_2_1", mass_kg=1.0,
                             inertia_diag=(0.011549, 0.011368, 0.019444), arm_length_m=0.315,
                             k_f=1.6073e-5, k_m=2.7988e-7)

    @classmethod
    def thesis_table_3_1(cls) -> "MultirotorParams":
        """MK-Quadro with the interaction ring, table 3.1 (m = 1.5 kg, L = 0.34 m)."""
        return cls.quadrotor(name="quadrotor_table_3_1", mass_kg=1.5,
                             inertia_diag=(0.011549, 0.011368, 0.019444), arm_length_m=0.315,
                             k_f=1.6073e-5, k_m=2.7988e-7, ring_radius_m=0.34)

    @classmethod
    def thesis_table_4_1(cls) -> "MultirotorParams":
        """Quadrotor of the ASTC chapter, table 4.1."""
        return cls.quadrotor(name="quadrotor_table_4_1", mass_kg=2.6,
                             inertia_diag=(0.0488, 0.0488, 0.0956), arm_length_m=0.215,
                             k_f=5.42e-5, k_m=1.1e-6)

    @classmethod
    def thesis_table_5_2(cls) -> "MultirotorParams":
        """Tilted-propeller hexarotor prototype, table 5.2 (alpha = 25 deg, beta = 15 deg)."""
        return cls.hexarotor(name="hexarotor_table_5_2", mass_kg=2.925,
                             inertia_diag=(0.099, 0.098, 0.191), arm_length_m=0.355,
                             k_f=1.27e-3, k_m=2.45e-5, alpha_rad=0.436332, beta_rad=0.261799)

    @classmethod
    def thesis_table_6_1(cls) -> "MultirotorParams":
        """Fully actuated hexarotor of chapter 6, table 6.1 (alpha = 40 deg, beta = 5 deg, l = 0.4 m)."""
        return cls.hexarotor(name="hexarotor_table_6_1", mass_kg=1.0,
                             inertia_diag=(0.011549, 0.011368, 0.019444), arm_length_m=0.4,
                             k_f=1.6073e-5, k_m=2.7988e-7, alpha_rad=0.698132,
                             beta_rad=0.0872665)

    @classmethod
    def thesis_sec_5_5(cls) -> "MultirotorParams":
        """The vehicle of the sec 5.4/5.5 simulations: table 5.2's mass, inertia, k_f, k_m with the arm length
        L = 0.4 m those sections use (the thesis prints no other), untilted (set the tilts with
        ``design.with_pattern``)."""
        return cls.hexarotor(name="hexarotor_sec_5_5", mass_kg=2.925, inertia_diag=(0.099, 0.098, 0.191),
                             arm_length_m=0.4, k_f=1.27e-3, k_m=2.45e-5, alpha_rad=0.0, beta_rad=0.0)

    PRESETS = ("thesis_table_2_1", "thesis_table_3_1", "thesis_table_4_1", "thesis_table_5_2",
               "thesis_table_6_1", "thesis_sec_5_5")

    @classmethod
    def preset(cls, name: str) -> "MultirotorParams":
        """A thesis preset by name (one of ``PRESETS``)."""
        if name not in cls.PRESETS:
            raise ValueError(f"vehicle preset '{name}': unknown; allowed: {list(cls.PRESETS)}")
        return getattr(cls, name)()

    # ---------------------------------------------------------------------------------------------
    @classmethod
    def from_yaml(cls, *, filename=None, data=None, child_name=None) -> "MultirotorParams":
        """The params of a YAML file or text; a key given twice in one mapping is refused."""
        params = load_dataclass(cls, filename=filename, data=data, child_name=child_name)
        refuse_repeated_keys(pathlib.Path(filename).read_text(encoding="utf-8") if filename is not None else data,
                             f"{cls.__name__} from {filename if filename is not None else 'YAML data'}")
        return params

    def to_yaml(self, filename=None, *, child_name=None) -> str:
        return save_dataclass(self, filename, child_name=child_name)


# --------------------------------------------------------------------------------------------------
# YAML I/O for frozen dataclasses
# --------------------------------------------------------------------------------------------------
# pydrake's yaml_load_typed assigns fields one by one, which a frozen dataclass forbids, and it needs a
# default for every field. So YAML goes through a mutable twin of each frozen schema (same fields, every
# one defaulted), then into the frozen class's constructor, which validates.
_TWINS: dict = {}


def _twin_type(tp):
    """The mutable twin of a type annotation (recursing into List/Tuple/Optional)."""
    origin = typing.get_origin(tp)
    if dataclasses.is_dataclass(tp):
        return _mutable_twin(tp)
    if origin in (tuple, list, typing.Tuple, typing.List):
        args = [a for a in typing.get_args(tp) if a is not Ellipsis]
        return list[_twin_type(args[0])] if args else list
    if origin is typing.Union:
        return typing.Union[tuple(_twin_type(a) for a in typing.get_args(tp))]
    if origin in (dict, typing.Dict):
        key, value = typing.get_args(tp)
        return typing.Dict[key, _twin_type(value)]
    if tp is typing.Any:  # a scalar-or-per-axis number (e.g. AdmittanceParams.mass_kg): YAML gives a scalar
        return float
    return tp


def _mutable_twin(cls):
    if cls in _TWINS:
        return _TWINS[cls]
    hints = typing.get_type_hints(cls)
    fields = []
    for f in dataclasses.fields(cls):
        tp = _twin_type(hints[f.name])
        if f.default is not dataclasses.MISSING:
            default = dataclasses.field(default=f.default)
            if dataclasses.is_dataclass(f.default):
                default = dataclasses.field(default_factory=lambda d=f.default: _to_twin(d))
        elif f.default_factory is not dataclasses.MISSING:
            default = dataclasses.field(default_factory=lambda ff=f.default_factory: _to_twin(ff()))
        elif dataclasses.is_dataclass(tp):
            default = dataclasses.field(default_factory=tp)
        elif typing.get_origin(tp) in (list, typing.List):
            default = dataclasses.field(default_factory=list)
        elif typing.get_origin(tp) in (dict, typing.Dict):
            default = dataclasses.field(default_factory=dict)
        else:
            default = dataclasses.field(default=_placeholder(tp))
        fields.append((f.name, tp, default))
    twin = dataclasses.make_dataclass(cls.__name__, fields)
    twin.__frozen_class__ = cls
    _TWINS[cls] = twin
    return twin


def _placeholder(tp):
    if tp is float:
        return 0.0
    if tp is int:
        return 0
    if tp is str:
        return ""
    if tp is bool:
        return False
    return None


def _to_twin(obj):
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        twin = _mutable_twin(type(obj))
        return twin(**{f.name: _to_twin(getattr(obj, f.name)) for f in dataclasses.fields(obj)})
    if isinstance(obj, (list, tuple)):
        return [_to_twin(v) for v in obj]
    if isinstance(obj, dict):
        return {k: _to_twin(v) for k, v in obj.items()}
    return obj


def _from_twin(obj, path: str = ""):
    """The real (validated) objects of a twin tree; a failing constructor's ValueError gets the YAML path."""
    frozen = getattr(type(obj), "__frozen_class__", None)
    if frozen is not None:
        values = {f.name: _from_twin(getattr(obj, f.name), f"{path}.{f.name}" if path else f.name)
                  for f in dataclasses.fields(obj)}
        try:
            return frozen(**values)
        except ValueError as e:
            raise ValueError(f"{path}: {e}" if path else str(e)) from None
    if isinstance(obj, list):
        return [_from_twin(v, f"{path}[{k}]") for k, v in enumerate(obj)]
    if isinstance(obj, dict):
        return {k: _from_twin(v, f"{path}.{k}" if path else str(k)) for k, v in obj.items()}
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        for f in dataclasses.fields(obj):
            setattr(obj, f.name, _from_twin(getattr(obj, f.name), f"{path}.{f.name}" if path else f.name))
    return obj


def load_dataclass(schema, *, filename=None, data=None, child_name=None, defaults=None):
    """Load a (frozen) dataclass from YAML with ``pydrake.common.yaml.yaml_load_typed``.

    Unknown keys and, when ``defaults`` is None, missing keys raise ``ValueError``; values are then
    validated by the dataclass itself. ``defaults`` (an instance of ``schema``) supplies values for keys the
    YAML omits, so YAML files can hold overrides only. A key given twice in one mapping is the caller's to
    refuse (:func:`~drake_hri.validation.refuse_repeated_keys`: the user's text, as
    :meth:`MultirotorParams.from_yaml` does; the scenario loader checks the text it reads).
    """
    twin = _mutable_twin(schema)
    kwargs = dict(schema=twin, child_name=child_name)
    if filename is not None:
        kwargs["filename"] = str(filename)
    else:
        kwargs["data"] = data
    if defaults is not None:
        kwargs["defaults"] = _to_twin(defaults)
    else:
        kwargs["allow_schema_with_no_yaml"] = False
    try:
        loaded = yaml_load_typed(**kwargs)
    except RuntimeError as e:
        where = filename if filename is not None else "YAML data"
        raise ValueError(f"{schema.__name__} from {where}: {e}") from None
    return _from_twin(loaded)


def save_dataclass(obj, filename=None, *, child_name=None) -> str:
    """Dump a (frozen) dataclass to YAML text (and to ``filename`` if given)."""
    return yaml_dump_typed(_to_twin(obj), filename=None if filename is None else str(filename),
                           child_name=child_name)
