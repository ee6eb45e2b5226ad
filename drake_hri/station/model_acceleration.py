"""The acceleration a model predicts from the produced wrench and an external-force estimate."""

from __future__ import annotations

import math

from pydrake.math import RollPitchYaw
from pydrake.systems.framework import BasicVector, LeafSystem

from drake_hri.plant import STATE_SIZE


class ModelAcceleration(LeafSystem):
    """``p''_W = (R_WB f_B + F_ext_W) / m - g e_z`` (2.5): the translational dynamics with the produced rotor
    force and an observer's external-force estimate, in place of an accelerometer (a controller that reads
    p'' then has the estimate fed forward).

    .. pydrake_system::

        name: ModelAcceleration
        input_ports:
        - x
        - produced_wrench_B
        - F_ext_W
        output_ports:
        - pddot_W

    ``x`` (12) thesis state (its roll, pitch, yaw give R_WB); ``produced_wrench_B`` (6) [f_B (N); tau_B (N m)]
    the rotors produce; ``F_ext_W`` (3) [N, W] the estimated external force; ``pddot_W`` (3) [m/s^2, W].

    Args:
        mass_kg: m [kg] (the model's).
        gravity_mps2: g [m/s^2].
    """

    def __init__(self, mass_kg: float, gravity_mps2: float):
        super().__init__()
        if not (math.isfinite(mass_kg) and mass_kg > 0):
            raise ValueError(f"ModelAcceleration.mass_kg = {mass_kg!r}: must be finite and > 0")
        self._inv_m = 1.0 / mass_kg
        self._g = gravity_mps2
        self.x_input = self.DeclareVectorInputPort("x", STATE_SIZE)
        self.produced_wrench_input = self.DeclareVectorInputPort("produced_wrench_B", 6)
        self.F_ext_W_input = self.DeclareVectorInputPort("F_ext_W", 3)
        self.pddot_output = self.DeclareVectorOutputPort("pddot_W", BasicVector(3), self._calc)

    def _calc(self, context, output):
        R_WB = RollPitchYaw(self.x_input.Eval(context)[3:6]).ToRotationMatrix()
        a = (R_WB.multiply(self.produced_wrench_input.Eval(context)[:3]) + self.F_ext_W_input.Eval(context))
        a *= self._inv_m
        a[2] -= self._g
        output.SetFromVector(a)
