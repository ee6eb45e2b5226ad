"""The one place the campaign engine touches the scenario layer (``drake_hri.scenarios``)."""

from __future__ import annotations


def scenario_api(name_or_path: str, overrides_yaml: str, *, run: bool):
    """Validates or runs a scenario with ``overrides_yaml`` merged over its config.

    ``run=False``: the typed config (``scenarios.load`` where it exists, else ``scenarios.load_config``);
    raises ValueError naming an unknown key or a bad value. ``run=True``: the run's metrics, {name: float or
    None}, with its figures closed (nothing of the run outlives the call).
    """
    from drake_hri import scenarios
    if not run:
        if hasattr(scenarios, "load"):
            return scenarios.load(name_or_path, overrides_yaml=overrides_yaml)
        return scenarios.load_config(scenarios.find(name_or_path), overrides_yaml)
    import matplotlib.pyplot as plt
    result = scenarios.run(name_or_path, None, overrides_yaml=overrides_yaml)
    for fig in result.figures.values():
        plt.close(fig)
    return {str(k): (None if v is None else float(v)) for k, v in result.metrics.items()}
