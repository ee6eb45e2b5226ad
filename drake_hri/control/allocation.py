"""Rotor allocation: a body-wrench command -> rotor commands u = omega^2, clipped to the rotor bounds.

.. pydrake_system::

    name: RotorAllocation
    input_ports:
    - wrench_cmd
    output_ports:
    - rotor_command
    - produced_wrench_B
    - saturation

Inputs and outputs (body frame B, about the centre of mass):

* ``wrench_cmd``: for a fully actuated vehicle (rank Jbar = 6) the 6-vector ``[f_B (N); tau_B (N m)]``;
  for a parallel-axis vehicle (quadrotor, untilted hexarotor: rank 4, force along z_B only) the 4-vector
  ``[thrust (N); tau_B (N m)]`` of (2.16).
* ``rotor_command`` (n): ``u = clip(A^+ w, u_min, u_max)`` [(rad/s)^2], where A is Jbar (or its thrust and
  torque rows) and A^+ its inverse (square) or least-norm right inverse (n > rank).
* ``produced_wrench_B`` (6): ``Jbar u``, the wrench the clipped command really produces. Observers must
  be fed this, never the request, or saturation appears as a fake external wrench.
* ``saturation`` (n): +1 where a rotor was clipped at u_max, -1 at u_min, 0 otherwise.

At its limits: per-rotor clipping (no re-allocation), reported on ``saturation``; a non-finite command
raises a ValueError naming the port. A layout whose allocation is neither full rank 6 nor rank 4 with
parallel axes is refused at construction with its rank. All outputs have direct feedthrough.
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import LeafSystem

from drake_hri.geometry import allocation_matrix, allocation_properties
from drake_hri.params import MultirotorParams


class RotorAllocation(LeafSystem):
    """Maps a body-wrench command to clipped rotor commands (see the module docstring for the ports).

    Args:
        params: the vehicle.
    """

    def __init__(self, params: MultirotorParams):
        super().__init__()
        self._params = params
        J = allocation_matrix(params)
        props = allocation_properties(params)
        n = params.num_rotors
        if props.rank == 6:
            rows = slice(0, 6)
        elif props.rank == 4 and np.allclose(J[:2], 0.0, atol=1e-12 * np.abs(J).max()):
            rows = slice(2, 6)
        else:
            raise ValueError(
                f"{params.name}: allocation matrix Jbar has rank {props.rank}; RotorAllocation needs "
                "rank 6 (fully actuated) or rank 4 with all rotor axes parallel to z_B")
        A = J[rows]
        self._J = J
        self._A_pinv = np.linalg.pinv(A)
        self._u_min = params.u_min
        self._u_max = params.u_max
        self.wrench_size = A.shape[0]
        self.fully_actuated = props.rank == 6
        self.wrench_cmd_input = self.DeclareVectorInputPort("wrench_cmd", self.wrench_size)
        # Outputs depend on the command only (not on time or state): with a discrete controller upstream
        # they are computed once per controller update, not at every integrator stage.
        depends = {self.wrench_cmd_input.ticket()}
        self.rotor_command_output = self.DeclareVectorOutputPort(
            "rotor_command", n, self._calc_rotor_command, prerequisites_of_calc=depends)
        self.produced_wrench_output = self.DeclareVectorOutputPort(
            "produced_wrench_B", 6, self._calc_produced_wrench, prerequisites_of_calc=depends)
        self.saturation_output = self.DeclareVectorOutputPort(
            "saturation", n, self._calc_saturation, prerequisites_of_calc=depends)

    def unclipped_command(self, wrench_cmd) -> np.ndarray:
        """A^+ w before clipping (for analysis and tests)."""
        return self._A_pinv @ np.asarray(wrench_cmd, dtype=float)

    def _raw(self, context) -> np.ndarray:
        w = self.wrench_cmd_input.Eval(context)
        if not np.all(np.isfinite(w)):
            raise ValueError(f"RotorAllocation({self._params.name}).wrench_cmd = {w}: non-finite entry")
        return self._A_pinv @ w

    def _calc_rotor_command(self, context, output):
        output.SetFromVector(np.clip(self._raw(context), self._u_min, self._u_max))

    def _calc_produced_wrench(self, context, output):
        output.SetFromVector(self._J @ np.clip(self._raw(context), self._u_min, self._u_max))

    def _calc_saturation(self, context, output):
        u = self._raw(context)
        output.SetFromVector((u > self._u_max).astype(float) - (u < self._u_min).astype(float))
