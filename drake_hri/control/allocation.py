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
parallel axes is refused at construction with its rank. All outputs have direct feedthrough; the three
come from one cache entry, computed once per new command.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem, ValueProducer

from drake_hri.geometry import allocation_matrix, allocation_properties
from drake_hri.params import MultirotorParams
from drake_hri.systems_util import kernel


@kernel
def _allocate(w, A_pinv, J, u_min, u_max, out):
    """Writes [u = clip(A^+ w) (n), Jbar u (6), saturation (n)] into ``out``; False (writing nothing) for a
    non-finite w."""
    total = 0.0
    for j in range(w.shape[0]):
        total += w[j]
    if not math.isfinite(total):
        return False
    n = A_pinv.shape[0]
    for i in range(n):
        raw = 0.0
        for j in range(w.shape[0]):
            raw += A_pinv[i, j] * w[j]
        out[i] = min(max(raw, u_min[i]), u_max[i])
        out[n + 6 + i] = (1.0 if raw > u_max[i] else 0.0) - (1.0 if raw < u_min[i] else 0.0)
    for k in range(6):
        produced = 0.0
        for i in range(n):
            produced += J[k, i] * out[i]
        out[n + k] = produced
    return True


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
        self._J = np.ascontiguousarray(J)
        self._A_pinv = np.ascontiguousarray(np.linalg.pinv(A))
        self._u_min = np.asarray(params.u_min, dtype=float)
        self._u_max = np.asarray(params.u_max, dtype=float)
        self.wrench_size = A.shape[0]
        self.fully_actuated = props.rank == 6
        self.wrench_cmd_input = self.DeclareVectorInputPort("wrench_cmd", self.wrench_size)
        # Outputs depend on the command only (not on time or state): with a discrete controller upstream
        # they are computed once per controller update, not at every integrator stage.
        self._all = self.DeclareCacheEntry(
            "rotor_command, produced_wrench_B, saturation",
            ValueProducer(allocate=lambda: AbstractValue.Make(BasicVector(2 * n + 6)), calc=self._calc_all),
            prerequisites_of_calc={self.wrench_cmd_input.ticket()})
        depends = {self._all.ticket()}

        def output(name, block):
            return self.DeclareVectorOutputPort(
                name, len(range(2 * n + 6)[block]),
                lambda context, out: out.SetFromVector(self._all.Eval(context).value()[block]),
                prerequisites_of_calc=depends)

        self.rotor_command_output = output("rotor_command", slice(0, n))
        self.produced_wrench_output = output("produced_wrench_B", slice(n, n + 6))
        self.saturation_output = output("saturation", slice(n + 6, 2 * n + 6))

    def unclipped_command(self, wrench_cmd) -> np.ndarray:
        """A^+ w before clipping (for analysis and tests)."""
        return self._A_pinv @ np.asarray(wrench_cmd, dtype=float)

    def _calc_all(self, context, value):
        w = self.wrench_cmd_input.Eval(context)
        if not _allocate(w, self._A_pinv, self._J, self._u_min, self._u_max,
                         value.get_mutable_value().get_mutable_value()):
            raise ValueError(f"RotorAllocation({self._params.name}).wrench_cmd = {w}: non-finite entry")
