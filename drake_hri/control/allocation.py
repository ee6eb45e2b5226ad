"""Rotor allocation: a body-wrench command -> rotor commands u = omega^2, clipped to the rotor bounds.

.. pydrake_system::

    name: RotorAllocation
    input_ports:
    - wrench_cmd
    output_ports:
    - rotor_command
    - produced_wrench_B
    - saturation
    - unclipped_command

Inputs and outputs (body frame B, about the centre of mass):

* ``wrench_cmd``: for a fully actuated vehicle (rank Jbar = 6) the 6-vector ``[f_B (N); tau_B (N m)]``;
  for a parallel-axis vehicle (quadrotor, untilted hexarotor: rank 4, force along z_B only) the 4-vector
  ``[thrust (N); tau_B (N m)]`` of (2.16).
* ``rotor_command`` (n): ``u = clip(A^+ w, u_min, u_max)`` [(rad/s)^2], where A is Jbar (or its thrust and
  torque rows) and A^+ its inverse (square) or least-norm right inverse (n > rank).
* ``produced_wrench_B`` (6): ``Jbar u``, the wrench the clipped command really produces. Observers must
  be fed this, never the request, or saturation appears as a fake external wrench.
* ``saturation`` (n): +1 where a rotor was clipped at u_max, -1 at u_min, 0 otherwise.
* ``unclipped_command`` (n): ``A^+ w`` before the clip [(rad/s)^2] (C++; the station logs it and derives the
  flags from the samples with :meth:`SaturationFlags.of_samples`, so no Python runs at a log sample).

At its limits: per-rotor clipping (no re-allocation), reported on ``saturation``. A layout whose
allocation is neither full rank 6 nor rank 4 with parallel axes is refused at construction with its rank.

The allocation is linear with clipping, so it is Drake's C++ primitives (no Python runs when the plant
reads the command at each integrator stage): a ``MatrixGain`` A^+, a ``Saturation`` to the rotor bounds and
a ``MatrixGain`` Jbar; only the ``saturation`` flags are a Python system (one compiled kernel; the
station's logs sample ``unclipped_command`` instead), which also refuses a non-finite command with a
ValueError naming the port. Every controller of this library refuses
to publish a non-finite command (``validation.non_finite_error``), so none reaches the rotors; a
command from elsewhere is passed through as it is. All outputs have direct feedthrough and depend on the
command only.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.systems.framework import BasicVector, Diagram, DiagramBuilder, LeafSystem
from pydrake.systems.primitives import MatrixGain, Saturation

from drake_hri.geometry import allocation_matrix, allocation_properties
from drake_hri.params import MultirotorParams
from drake_hri.systems_util import kernel, prefixed


@kernel
def _saturation_flags(raw, u_min, u_max, out):
    """``out[k]`` = +1 if raw[k] > u_max[k], -1 if raw[k] < u_min[k], else 0; False if raw is not finite."""
    finite = True
    for k in range(raw.size):
        finite = finite and math.isfinite(raw[k])
        out[k] = 1.0 if raw[k] > u_max[k] else (-1.0 if raw[k] < u_min[k] else 0.0)
    return finite


class SaturationFlags(LeafSystem):
    """``saturation`` (n): +1 where a rotor's unclipped command ``raw`` (n) is above u_max, -1 below u_min,
    0 otherwise; ValueError naming ``owner``'s wrench_cmd if ``raw`` is not finite. Read by the logs (at
    the controller rate in chapter 2), so one compiled kernel."""

    def __init__(self, u_min, u_max, owner: str):
        super().__init__()
        self._u_min = np.asarray(u_min, dtype=float)
        self._u_max = np.asarray(u_max, dtype=float)
        self._owner = owner
        n = len(u_min)
        self.raw_input = self.DeclareVectorInputPort("raw", n)
        self.DeclareVectorOutputPort("saturation", BasicVector(n), self._calc,
                                     prerequisites_of_calc={self.raw_input.ticket()})

    def _calc(self, context, output):
        raw = self.raw_input.Eval(context)
        if not _saturation_flags(raw, self._u_min, self._u_max, output.get_mutable_value()):
            raise ValueError(f"{self._owner}.wrench_cmd: non-finite entry (unclipped command {raw})")

    def of_samples(self, raw: np.ndarray) -> np.ndarray:
        """The flags (k, n) of k samples (k, n) of the unclipped command, as the output gives them (a
        non-finite sample flags nothing: the controllers have refused it during the run)."""
        raw = np.ascontiguousarray(raw, dtype=float)
        flags = np.empty_like(raw)
        _saturation_flags_of_rows(raw, self._u_min, self._u_max, flags)
        return flags


@kernel
def _saturation_flags_of_rows(raw, u_min, u_max, out):
    """:func:`_saturation_flags` of every row of ``raw`` into the same row of ``out``."""
    for r in range(raw.shape[0]):
        _saturation_flags(raw[r], u_min, u_max, out[r])


class AllocationSystems:
    """The Drake systems of an allocation, added to a builder, with the ports of the module docstring:
    ``wrench_cmd_inputs`` (every port the command feeds), ``rotor_command_output``,
    ``produced_wrench_output`` (Drake's ``MatrixGain`` J on the rotor command), ``saturation_output`` (the
    :class:`SaturationFlags` ``saturation_flags`` of the command before saturation) and
    ``unclipped_command_output``.

    :class:`RotorAllocation` and ``TorquePriorityAllocation`` are these systems in a Diagram of their own
    (:func:`export_allocation`); ``AddVehicleLoop`` adds them to the loop's builder (a nested Diagram adds
    its own dependency tracking to every integrator stage).

    Args:
        builder: where ``produced`` and ``flags`` go, named by ``name(role)``.
        wrench_inputs, rotor_command: the ports the command feeds; the rotor command's output.
        unclipped: the system whose output is the command before saturation.
        J, u_min, u_max, owner: Jbar, the rotor bounds, the name the flags' errors give.
        unclipped_matrix: the matrix of ``unclipped`` (A^+ or Jbar^-1), for :meth:`unclipped_command`.
        command: the system that makes the rotor command when it is not a clip (``command``; None: the
            per-rotor clip of :func:`add_rotor_allocation`).
    """

    def __init__(self, builder, name, wrench_inputs, rotor_command, unclipped, J, owner, u_min, u_max,
                 unclipped_matrix, command=None):
        produced = builder.AddNamedSystem(name("produced"), MatrixGain(J))
        self.saturation_flags = builder.AddNamedSystem(name("flags"), SaturationFlags(u_min, u_max, owner))
        builder.Connect(rotor_command, produced.get_input_port())
        builder.Connect(unclipped.get_output_port(), self.saturation_flags.raw_input)
        self.wrench_cmd_inputs = list(wrench_inputs)
        self.rotor_command_output = rotor_command
        self.produced_wrench_output = produced.get_output_port()
        self.saturation_output = self.saturation_flags.get_output_port()
        self.unclipped_command_output = unclipped.get_output_port()
        self.wrench_size = unclipped_matrix.shape[1]
        self.fully_actuated = self.wrench_size == 6
        self._unclipped_matrix = unclipped_matrix
        self.command = command
        #: (size, indices) where the command is a block of a wider input (:func:`add_rotor_allocation`)
        self.wrench_cmd_block = None

    def unclipped_command(self, wrench_cmd) -> np.ndarray:
        """The command before saturation, A^+ w (or Jbar^-1 w)."""
        return self._unclipped_matrix @ np.asarray(wrench_cmd, dtype=float)


def export_allocation(diagram, builder, systems: AllocationSystems) -> None:
    """Exports ``systems``' ports from ``builder`` under the module docstring's names and builds it into
    ``diagram``, which gets the same port attributes (``wrench_cmd_input`` for the command)."""
    builder.ExportInput(systems.wrench_cmd_inputs[0], "wrench_cmd")
    for port in systems.wrench_cmd_inputs[1:]:
        builder.ConnectInput("wrench_cmd", port)
    builder.ExportOutput(systems.rotor_command_output, "rotor_command")
    builder.ExportOutput(systems.produced_wrench_output, "produced_wrench_B")
    builder.ExportOutput(systems.saturation_output, "saturation")
    builder.ExportOutput(systems.unclipped_command_output, "unclipped_command")
    builder.BuildInto(diagram)
    diagram.wrench_cmd_input = diagram.GetInputPort("wrench_cmd")
    diagram.rotor_command_output = diagram.GetOutputPort("rotor_command")
    diagram.produced_wrench_output = diagram.GetOutputPort("produced_wrench_B")
    diagram.saturation_output = diagram.GetOutputPort("saturation")
    diagram.unclipped_command_output = diagram.GetOutputPort("unclipped_command")
    diagram.saturation_flags = systems.saturation_flags
    diagram.wrench_size = systems.wrench_size
    diagram.fully_actuated = systems.fully_actuated


def add_rotor_allocation(builder, prefix: str, params: MultirotorParams, *,
                         wrench_cmd_block=None) -> AllocationSystems:
    """The systems of :class:`RotorAllocation` for ``params``, added to ``builder`` (named ``<prefix>/<role>``).

    ``wrench_cmd_block`` = (size, indices): the command is the block ``indices`` (in order) of an input of
    ``size``, a controller's published state read without a Selector; the gain is A^+ on those columns and
    zero on the others, which sums the same products in the same order."""
    J = allocation_matrix(params)
    props = allocation_properties(params)
    if props.rank == 6:
        rows = slice(0, 6)
    elif props.rank == 4 and np.allclose(J[:2], 0.0, atol=1e-12 * np.abs(J).max()):
        rows = slice(2, 6)
    else:
        raise ValueError(
            f"{params.name}: allocation matrix Jbar has rank {props.rank}; RotorAllocation needs "
            "rank 6 (fully actuated) or rank 4 with all rotor axes parallel to z_B")
    A_pinv = np.linalg.pinv(J[rows])
    u_min, u_max = np.asarray(params.u_min, dtype=float), np.asarray(params.u_max, dtype=float)
    name = prefixed(prefix)
    gain = A_pinv
    if wrench_cmd_block is not None:
        size, indices = wrench_cmd_block
        indices = list(indices)
        if (len(indices) != A_pinv.shape[1] or indices != sorted(set(indices))
                or not 0 <= indices[0] <= indices[-1] < size):
            raise ValueError(f"wrench_cmd_block = {wrench_cmd_block!r}: needs {A_pinv.shape[1]} increasing "
                             "indices into an input of its size")
        gain = np.zeros((A_pinv.shape[0], size))
        gain[:, indices] = A_pinv
    unclipped = builder.AddNamedSystem(name("unclipped"), MatrixGain(gain))
    clip = builder.AddNamedSystem(name("clip"), Saturation(u_min, u_max))
    builder.Connect(unclipped.get_output_port(), clip.get_input_port())
    systems = AllocationSystems(builder, name, [unclipped.get_input_port()], clip.get_output_port(), unclipped, J,
                                f"RotorAllocation({params.name})", u_min, u_max, A_pinv)
    systems.wrench_cmd_block = wrench_cmd_block
    return systems


class RotorAllocation(Diagram):
    """Maps a body-wrench command to clipped rotor commands (see the module docstring for the ports).

    Args:
        params: the vehicle.
    """

    def __init__(self, params: MultirotorParams):
        super().__init__()
        builder = DiagramBuilder()
        self._systems = add_rotor_allocation(builder, "", params)
        export_allocation(self, builder, self._systems)

    def unclipped_command(self, wrench_cmd) -> np.ndarray:
        """A^+ w before clipping (for analysis and tests)."""
        return self._systems.unclipped_command(wrench_cmd)
