"""Sensors: the state measurement that stands in for the thesis' EKF / Vicon estimates (and, below, the
sensor ring of chapter 3).
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.systems.framework import LeafSystem

from drake_hri.plant import P_W, RPY, STATE_SIZE, V_W, W_B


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


class StateMeasurement(LeafSystem):
    """Samples the thesis state every ``period_s`` and adds seeded Gaussian noise (zero-order hold).

    .. pydrake_system::

        name: StateMeasurement
        input_ports:
        - x
        output_ports:
        - x_measured

    ``x`` (12) thesis state; ``x_measured`` (12) the last sample plus noise, held between samples (no
    direct feedthrough). The generator is re-seeded at initialization, so each simulation from the same
    initial conditions sees the same noise sequence.

    Args:
        period_s: sampling period [s], > 0.
        noise: MeasurementNoise (default noise-free).
    """

    def __init__(self, period_s: float, noise: MeasurementNoise = None):
        super().__init__()
        if not period_s > 0:
            raise ValueError(f"StateMeasurement.period_s = {period_s!r}: must be > 0")
        self._noise = noise or MeasurementNoise()
        self._std = self._noise.std_vector()
        self._rng = np.random.default_rng(self._noise.seed)
        self.period_s = period_s
        self.x_input = self.DeclareVectorInputPort("x", STATE_SIZE)
        self._state = self.DeclareDiscreteState(STATE_SIZE)
        self.DeclarePeriodicDiscreteUpdateEvent(period_s, 0.0, self._sample)
        self.DeclareInitializationDiscreteUpdateEvent(self._initialize)
        self.x_measured_output = self.DeclareStateOutputPort("x_measured", self._state)

    def _measure(self, context, discrete_state):
        x = self.x_input.Eval(context)
        discrete_state.get_mutable_vector(self._state).SetFromVector(
            x + self._std * self._rng.standard_normal(STATE_SIZE))

    def _initialize(self, context, discrete_state):
        self._rng = np.random.default_rng(self._noise.seed)
        self._measure(context, discrete_state)

    def _sample(self, context, discrete_state):
        self._measure(context, discrete_state)
