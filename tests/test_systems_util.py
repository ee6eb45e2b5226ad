"""The published state read in C++: every Selector output equals the system's own block port, and is
recomputed only when the state changes (not at each new time, as a Demultiplexer's outputs would be). The
compile notice: one line when kernels compile, none when they load from the cache. An update's output holds
the context's state on entry, which the update kernels read their current state from."""

import numpy as np
from pydrake.systems.framework import BasicVector, DiagramBuilder, LeafSystem

from drake_hri.control.astc import FullyActuatedAstcController
from drake_hri.observers import MomentumObserver
from drake_hri.params import MultirotorParams
from drake_hri.systems_util import published_selector


class _Counter(LeafSystem):
    """Copies its input; counts how often its output is computed (prerequisite: the input only)."""

    def __init__(self, size):
        super().__init__()
        self.calls = 0
        self.u = self.DeclareVectorInputPort("u", size)
        self.DeclareVectorOutputPort("y", BasicVector(size), self._calc, prerequisites_of_calc={self.u.ticket()})

    def _calc(self, context, output):
        self.calls += 1
        output.SetFromVector(self.u.Eval(context))


def _systems():
    hexarotor = MultirotorParams.thesis_table_5_2().with_tilts(0.3, 0.2)
    return [MomentumObserver(MultirotorParams.thesis_table_3_1()), FullyActuatedAstcController(hexarotor)]


def test_every_selector_output_is_its_block():
    rng = np.random.default_rng(3)
    for system in _systems():
        builder = DiagramBuilder()
        builder.AddNamedSystem("s", system)
        ports = published_selector(builder, system)
        assert set(ports) == set(system.published_blocks)
        diagram = builder.Build()
        context = diagram.CreateDefaultContext()
        sub = system.GetMyContextFromRoot(context)
        state = sub.get_mutable_discrete_state(0).get_mutable_value()
        state[:] = rng.normal(size=state.size)
        for name, port in ports.items():
            block = system.GetOutputPort(name).Eval(sub)
            np.testing.assert_array_equal(port.Eval(port.get_system().GetMyContextFromRoot(context)), block)
            np.testing.assert_array_equal(block, state[system.published_blocks[name].start:
                                                        system.published_blocks[name].stop])


def test_a_selector_output_is_not_recomputed_when_only_time_moves():
    system = _systems()[0]
    builder = DiagramBuilder()
    builder.AddNamedSystem("s", system)
    port = published_selector(builder, system)["F_ext_W"]
    counter = builder.AddSystem(_Counter(3))
    builder.Connect(port, counter.u)
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    sub = counter.GetMyContextFromRoot(context)
    for t in (0.1, 0.2, 0.3):
        context.SetTime(t)
        counter.get_output_port().Eval(sub)
    assert counter.calls == 1
    system.GetMyContextFromRoot(context).get_mutable_discrete_state(0).get_mutable_value()[12] = 1.0
    np.testing.assert_array_equal(counter.get_output_port().Eval(sub), [1.0, 0.0, 0.0])
    assert counter.calls == 2


def test_compile_notice_says_once_that_kernels_compile_and_nothing_for_a_compiled_one(capsys):
    """The first numba compile while a ``CompileNotice`` watches prints one line naming the run; later
    compiles (in the same or a second watch, as the workbench's build and first advance), a call of an
    already compiled kernel and code outside the watch print nothing."""
    import numba
    from drake_hri.systems_util import CompileNotice

    def fresh():  # a kernel numba has not compiled in this process (no disk cache: cache=False)
        return numba.njit(cache=False)(lambda x: x + 1.0)

    compiled = fresh()
    compiled(1.0)
    capsys.readouterr()
    notice = CompileNotice("my_run")
    with notice.watching():
        compiled(2.0)  # compiled already: no compile
        assert capsys.readouterr().err == "" and not notice.said
        fresh()(1.0)
        fresh()(1.0)
    with notice.watching():
        fresh()(1.0)
    err = capsys.readouterr().err.splitlines()
    assert notice.said and len(err) == 1 and err[0].startswith("my_run: compiling its kernels at their first use"), err
    fresh()(1.0)
    assert capsys.readouterr().err == ""


def test_an_update_starts_from_the_context_state_as_the_update_kernels_read_it():
    """What ``current_state_into`` relies on: Drake hands an initialization and a periodic discrete update a
    DiscreteValues that already holds the context's discrete state, every group of it, in the Simulator and
    through ``EvalUniquePeriodicDiscreteUpdate``. Each update here records what its output holds on entry
    and then writes a new state, so a recorded value that is not the context's shows."""
    from pydrake.systems.analysis import Simulator

    class Recorder(LeafSystem):
        def __init__(self):
            super().__init__()
            self.groups = [self.DeclareDiscreteState(np.array([1.0, 2.0])), self.DeclareDiscreteState(3)]
            self.DeclareInitializationDiscreteUpdateEvent(self._update)
            self.DeclarePeriodicDiscreteUpdateEvent(0.1, 0.0, self._update)
            self.seen = []

        def _update(self, context, discrete_state):
            entry = [discrete_state.get_mutable_value(g).copy() for g in self.groups]
            self.seen.append((entry, [context.get_discrete_state(g).value().copy() for g in self.groups]))
            for k, g in enumerate(self.groups):
                discrete_state.get_mutable_value(g)[:] += 10.0 * (len(self.seen) + k)

    system = Recorder()
    simulator = Simulator(system)
    simulator.AdvanceTo(0.55)
    system.EvalUniquePeriodicDiscreteUpdate(simulator.get_context())
    assert len(system.seen) == 8  # initialization, t = 0, 0.1, ..., 0.5, and the evaluation
    for entry, state in system.seen:
        for a, b in zip(entry, state):
            np.testing.assert_array_equal(a, b)
    assert system.seen[-1][1][0][0] > 100.0  # the states did move
