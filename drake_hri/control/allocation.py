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
parallel axes is refused at construction with its rank. All outputs have direct feedthrough; each is
computed from the command by one compiled kernel, once per new command.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.systems.framework import LeafSystem

from drake_hri.geometry import allocation_matrix, allocation_properties
from drake_hri.params import MultirotorParams
from drake_hri.systems_util import kernel


#: The blocks of :func:`_allocate`'s output.
ROTOR_COMMAND, PRODUCED_WRENCH, SATURATION = 0, 1, 2


@kernel
def _allocate(w, A_pinv, J, u_min, u_max, block, out):
    """Writes one block of the allocation of w into ``out``: ``ROTOR_COMMAND`` u = clip(A^+ w) (n),
    ``PRODUCED_WRENCH`` Jbar u (6) or ``SATURATION`` (n); False (writing nothing) for a non-finite w."""
    total = 0.0
    for j in range(w.shape[0]):
        total += w[j]
    if not math.isfinite(total):
        return False
    if block == PRODUCED_WRENCH:
        for k in range(6):
            out[k] = 0.0
    for i in range(A_pinv.shape[0]):
        raw = 0.0
        for j in range(w.shape[0]):
            raw += A_pinv[i, j] * w[j]
        if block == ROTOR_COMMAND:
            out[i] = min(max(raw, u_min[i]), u_max[i])
        elif block == SATURATION:
            out[i] = (1.0 if raw > u_max[i] else 0.0) - (1.0 if raw < u_min[i] else 0.0)
        else:
            u = min(max(raw, u_min[i]), u_max[i])
            for k in range(6):
                out[k] += J[k, i] * u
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
        # each is computed once per controller update, not at every integrator stage.
        depends = {self.wrench_cmd_input.ticket()}

        def output(name, size, block):
            return self.DeclareVectorOutputPort(
                name, size, lambda context, out: self._calc(context, block, out.get_mutable_value()),
                prerequisites_of_calc=depends)

        self.rotor_command_output = output("rotor_command", n, ROTOR_COMMAND)
        self.produced_wrench_output = output("produced_wrench_B", 6, PRODUCED_WRENCH)
        self.saturation_output = output("saturation", n, SATURATION)

    def unclipped_command(self, wrench_cmd) -> np.ndarray:
        """A^+ w before clipping (for analysis and tests)."""
        return self._A_pinv @ np.asarray(wrench_cmd, dtype=float)

    def _calc(self, context, block, out):
        w = self.wrench_cmd_input.Eval(context)
        if not _allocate(w, self._A_pinv, self._J, self._u_min, self._u_max, block, out):
            raise ValueError(f"RotorAllocation({self._params.name}).wrench_cmd = {w}: non-finite entry")
