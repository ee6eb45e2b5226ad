"""The one place the campaign engine touches the scenario layer (``drake_hri.scenarios``)."""

from __future__ import annotations


def scenario_api(name_or_path: str, overrides_yaml: str, *, run: bool):
    """Validates or runs a scenario with ``overrides_yaml`` merged over it.

    ``run=False``: the typed scenario (``scenarios.load``; a scenario still in the builder format:
    ``scenarios.load_config``); raises ValueError naming an unknown key or a bad value. ``run=True``: the
    run's metrics, {name: float or None}, with its figures closed (nothing of the run outlives the call);
    a run that stopped early (a system raised: the station keeps the partial logs) raises RuntimeError
    with its error.
    """
    from drake_hri import scenarios
    if not run:
        entry = scenarios.find(name_or_path)
        if hasattr(scenarios, "load") and not getattr(entry, "legacy", False):
            return scenarios.load(name_or_path, overrides_yaml=overrides_yaml)
        return scenarios.load_config(entry, overrides_yaml)
    import inspect

    import matplotlib.pyplot as plt
    quiet = {"progress": False} if "progress" in inspect.signature(scenarios.run).parameters else {}
    result = scenarios.run(name_or_path, None, overrides_yaml=overrides_yaml, **quiet)
    for fig in result.figures.values():
        plt.close(fig)
    if getattr(result, "partial", False) or getattr(result, "error", ""):
        raise RuntimeError(f"the run stopped at t = {getattr(result, 'simulated_s', float('nan')):.6g} s: "
                           f"{getattr(result, 'error', '') or 'partial run'}")
    return {str(k): (None if v is None else float(v)) for k, v in result.metrics.items()}
