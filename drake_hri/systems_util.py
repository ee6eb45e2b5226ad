"""Scaffolding shared by the library's periodic systems: discrete state published as output ports, and the
compiled per-tick kernels.

Every controller, observer and splitter of the thesis runs its law in one periodic discrete update and
publishes blocks of that discrete state as outputs (no direct feedthrough): :func:`declare_published_state`
declares both, and also the whole group as the C++ output ``published_state``, from which
:func:`published_selector` reads the blocks through a Drake ``Selector`` with no Python callback (what the
station wires, for the signals read at every tick). The arithmetic of each 1 kHz update is a ``numba``
kernel (:func:`kernel`), compiled once and cached on disk (``__pycache__``), so a tick pays neither
Python's per-operation cost on 3-vectors nor the allocation of small numpy arrays; benchmarks/README.md
gives the numbers behind that choice.
"""

from __future__ import annotations

import contextlib
import sys
import typing

import numba
from numba.core import event
from pydrake.systems.framework import BasicVector
from pydrake.systems.primitives import Selector, SelectorParams


def kernel(function):
    """Compiles ``function`` with numba (nopython, cached on disk, IEEE arithmetic: no fastmath).

    The compiled function keeps the Python original as ``.py_func`` (benchmarks time both). The first run
    on a machine compiles every kernel, so the kernels keep their compile time short: element loops rather
    than slice assignments and arrays built from lists (each pulls in numpy's broadcasting and its
    error-message formatting), and arguments of one type per kernel (an integer literal, a writable and a
    read-only array each give a kernel another compilation)."""
    return numba.njit(cache=True, fastmath=False)(function)


@kernel
def current_state_into(update, state):
    """Copies ``update`` into ``state``. A discrete update's output holds the context's discrete state when
    its handler is called (Drake's ``LeafSystem`` initialises it so), so an update kernel that reads its
    current state from there spares its handler a read of the context's, a Python round trip of its own; the
    kernel then reads ``state`` and writes ``update``, as with two separate arrays."""
    for i in range(update.shape[0]):
        state[i] = update[i]


class CompileNotice(event.Listener):
    """Says once, on stderr, that numba is compiling: at the first compile (a kernel called for the first
    time with no entry in numba's disk cache: the first run on a machine, or after the kernel's code changed)
    while :meth:`watching`, one line naming ``label``, so that the seconds of compiling before a first step
    are not silent. Loading a cached kernel says nothing."""

    def __init__(self, label: str):
        self._label = label
        self.said = False

    @contextlib.contextmanager
    def watching(self):
        with event.install_listener("numba:compile", self):
            yield self

    def on_start(self, _event):
        if not self.said:
            self.said = True
            print(f"{self._label}: compiling its kernels at their first use on this machine (numba keeps them "
                  "in its disk cache: later runs skip this)", file=sys.stderr, flush=True)

    def on_end(self, _event):
        pass


def declare_published_state(system, initial, period_s: float, update, **blocks):
    """Declares one discrete state group, initialised to ``initial`` and updated every ``period_s`` by
    ``update(context, discrete_state)``, one output port per keyword ``name=slice`` that copies that
    block of it (prerequisite: the state only, so no direct feedthrough), and the output
    ``published_state``: the whole group, copied by Drake (``DeclareStateOutputPort``).

    Returns (the group's number, output ports in ``blocks`` order). The number is a plain int: pydrake's
    ``get_mutable_value``, ``get_discrete_state`` and ``DiscreteValues.value`` take one faster than a
    ``DiscreteStateIndex`` (which the tickets want: ``DiscreteStateIndex(number)``)."""
    index = system.DeclareDiscreteState(initial)
    system.DeclarePeriodicDiscreteUpdateEvent(period_s, 0.0, update)
    ticket = {system.discrete_state_ticket(index)}
    number = int(index)
    size = len(initial)
    ports = []
    for name, block in blocks.items():
        ports.append(system.DeclareVectorOutputPort(
            name, BasicVector(len(range(size)[block])),
            lambda context, out, block=block: out.SetFromVector(context.get_discrete_state().value(number)[block]),
            prerequisites_of_calc=ticket))
    system.published_state_output = system.DeclareStateOutputPort("published_state", index)
    system.published_blocks = {name: range(size)[block] for name, block in blocks.items()}
    return number, ports


def published_selector(builder, system) -> typing.Dict[str, typing.Any]:
    """Every block of ``system``'s published state (:func:`declare_published_state`) as an output of one Drake
    ``Selector`` added to ``builder`` (named ``<system>/published``) on its ``published_state``, by block name:
    the same values as ``system.GetOutputPort(name)``, copied without a Python callback, and like them
    recomputed only when the state changes (a ``Demultiplexer``'s outputs also depend on time)."""
    blocks = system.published_blocks
    P = SelectorParams
    params = P(inputs=[P.InputPortParams(name="published_state", size=system.published_state_output.size())],
               outputs=[P.OutputPortParams(name=name, selections=[
                   P.OutputSelection(input_port_index=0, input_offset=k) for k in block])
                   for name, block in blocks.items()])
    selector = builder.AddNamedSystem(f"{system.get_name()}/published", Selector(params))
    builder.Connect(system.published_state_output, selector.get_input_port())
    return {name: selector.GetOutputPort(name) for name in blocks}


def prefixed(prefix: str):
    """``role -> "<prefix>/<role>"`` (no prefix: the bare role): the names of the systems a part adds to a
    builder (``AddVehicleLoop`` adds the parts' systems to the loop's builder, not nested Diagrams)."""
    return (lambda role: f"{prefix}/{role}") if prefix else (lambda role: role)


@kernel
def lu_solve(A, B):
    """Solves A X = B in place (X into B) by Gaussian elimination with partial pivoting; A is overwritten.

    For the small square systems inside compiled ticks (numba's numpy.linalg would need SciPy's LAPACK)."""
    n, m = A.shape[0], B.shape[1]
    for k in range(n):
        pivot = k
        for i in range(k + 1, n):
            if abs(A[i, k]) > abs(A[pivot, k]):
                pivot = i
        if pivot != k:
            for j in range(n):
                A[k, j], A[pivot, j] = A[pivot, j], A[k, j]
            for j in range(m):
                B[k, j], B[pivot, j] = B[pivot, j], B[k, j]
        for i in range(k + 1, n):
            factor = A[i, k] / A[k, k]
            for j in range(k + 1, n):
                A[i, j] -= factor * A[k, j]
            for j in range(m):
                B[i, j] -= factor * B[k, j]
    for k in range(n - 1, -1, -1):
        for j in range(m):
            value = B[k, j]
            for i in range(k + 1, n):
                value -= A[k, i] * B[i, j]
            B[k, j] = value / A[k, k]
