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
