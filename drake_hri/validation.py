"""Input checks shared by every dataclass and system: each raises ValueError naming the field, its value
and what is allowed, so bad input fails where it enters, never as a NaN three systems later."""

import math

import numpy as np


def finite(value, name: str) -> float:
    """``value`` as a float; ValueError unless it is finite."""
    value = float(value)
    if not np.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value}")
    return value


def positive(value, name: str, allow_none: bool = False):
    """``value`` as a float; ValueError unless finite and > 0 (None passes when ``allow_none``)."""
    if value is None and allow_none:
        return None
    value = float(value)
    if not (np.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be finite and > 0, got {value}")
    return value


def is_seed(value) -> bool:
    """Whether ``value`` is a seed Drake's RandomGenerator takes: an integer in [0, 2**32 - 1] (a uint32)."""
    return isinstance(value, (int, np.integer)) and not isinstance(value, bool) and 0 <= value <= 2**32 - 1


def non_negative(value, name: str) -> float:
    """``value`` as a float; ValueError unless finite and >= 0."""
    value = float(value)
    if not (np.isfinite(value) and value >= 0):
        raise ValueError(f"{name} must be finite and >= 0, got {value}")
    return value


def vector(value, size: int, name: str) -> np.ndarray:
    """``value`` as a finite float array of shape (size,); ValueError naming it otherwise."""
    array = np.asarray(value, dtype=float)
    if array.shape != (size,):
        raise ValueError(f"{name} must have shape ({size},), got shape {array.shape}")
    if not math.isfinite(array.sum()):  # a NaN or inf entry makes the sum non-finite (cheap in kHz loops)
        raise ValueError(f"{name} must be finite, got {array}")
    return array


def finite_tuple(name: str, value, size: int = None) -> tuple:
    """``value`` as a tuple of floats; ValueError unless it is a sequence of numbers with ``size`` entries (when
    given), all finite."""
    try:
        values = tuple(float(v) for v in value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} = {value!r}: must be a list of numbers"
                         + (f" ({size} entries)" if size is not None else "")) from None
    if size is not None and len(values) != size:
        raise ValueError(f"{name} = {value!r}: needs {size} entries")
    if not all(math.isfinite(v) for v in values):
        raise ValueError(f"{name} = {value!r}: every entry must be finite")
    return values


def all_positive(name: str, values: tuple) -> None:
    """ValueError unless every entry of ``values`` is > 0."""
    if not all(v > 0 for v in values):
        raise ValueError(f"{name} = {values!r}: every entry must be > 0")


def rigid_body_model(owner: str, mass_kg: float, inertia_matrix, gravity_mps2: float):
    """(m, I_B (3x3 array), g) of a controller's vehicle model; ValueError naming ``owner``'s field unless
    m > 0, I_B is 3x3 symmetric positive definite and g > 0 (all finite)."""
    I = np.asarray(inertia_matrix, dtype=float)
    if not (math.isfinite(mass_kg) and mass_kg > 0):
        raise ValueError(f"{owner}.mass_kg = {mass_kg!r}: must be > 0")
    if I.shape != (3, 3) or not np.all(np.isfinite(I)) or not np.allclose(I, I.T) or not np.all(
            np.linalg.eigvalsh(I) > 0):
        raise ValueError(f"{owner}.inertia_matrix = {I.tolist()}: must be 3x3 symmetric positive definite")
    if not (math.isfinite(gravity_mps2) and gravity_mps2 > 0):
        raise ValueError(f"{owner}.gravity_mps2 = {gravity_mps2!r}: must be > 0")
    return float(mass_kg), I, float(gravity_mps2)


def non_finite_error(system: str, t, **inputs) -> ValueError:
    """The error of a tick (at time ``t``, or None outside a simulation) whose kernel met a non-finite number:
    naming the inputs that hold one, or, when every input is finite, saying that the command computed from
    them is not (it never reaches the rotors)."""
    at = "" if t is None else f" at t = {t} s"
    bad = [f"{name} = {np.asarray(value)}" for name, value in inputs.items() if not np.all(np.isfinite(value))]
    if bad:
        return ValueError(f"{system}: non-finite input {', '.join(bad)}{at}")
    given = ", ".join(f"{name} = {np.asarray(value)}" for name, value in inputs.items())
    return ValueError(f"{system}: the command computed{at} is non-finite, from the finite inputs {given}")


def refuse_repeated_keys(text: str, where: str) -> None:
    """ValueError at the second of two equal keys in one mapping of the YAML ``text``, which PyYAML's readers
    (Drake's among them) resolve to the last one without a word; merge keys ``<<`` aside (the keys written
    beside one override the merged ones, as YAML says). Text the reader could not parse is not checked."""
    import yaml
    try:
        root = yaml.compose(text, Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader))  # libyaml: a few ms
    except yaml.YAMLError:
        return
    visited, stack = set(), [root]
    while stack:
        node = stack.pop()
        if node is None or id(node) in visited:  # an alias is the anchored node itself: visited once
            continue
        visited.add(id(node))
        if isinstance(node, yaml.MappingNode):
            first = {}
            for key, value in node.value:
                if isinstance(key, yaml.ScalarNode) and key.tag != "tag:yaml.org,2002:merge":
                    if (key.tag, key.value) in first:
                        mark = key.start_mark
                        raise ValueError(f"{where}:{mark.line + 1}:{mark.column + 1}: key '{key.value}' appears twice "
                                         f"in one mapping (first at line {first[key.tag, key.value] + 1}); keep one")
                    first[key.tag, key.value] = key.start_mark.line
                stack.extend((key, value))
        elif isinstance(node, yaml.SequenceNode):
            stack.extend(node.value)
