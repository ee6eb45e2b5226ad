"""The one place the campaign engine touches the scenario layer (``drake_hri.scenarios``)."""

from __future__ import annotations


def scenario_api(name_or_path: str, overrides_yaml: str, *, run: bool):
    """Validates or runs a scenario with ``overrides_yaml`` merged over it.

    ``run=False``: the typed scenario (``scenarios.load``); raises ValueError naming an unknown key or a bad
    value. ``run=True``: the run's metrics, {name: float or None}, with no figure drawn (nothing of the run
    outlives the call); a run that stopped early (a system raised: the station keeps the partial logs)
    raises RuntimeError with its error.
    """
    from drake_hri import scenarios
    if not run:
        return scenarios.load(name_or_path, overrides_yaml=overrides_yaml)
    result = scenarios.run(name_or_path, None, overrides_yaml=overrides_yaml, progress=False, figures=False)
    if result.partial or result.error:
        raise RuntimeError(f"the run stopped at t = {result.simulated_s:.6g} s: {result.error or 'partial run'}")
    return {str(k): (None if v is None else float(v)) for k, v in result.metrics.items()}


def read_yaml(path):
    """A YAML file's data, or a ValueError naming the file (not UTF-8 text, or the line of a syntax error)."""
    from drake_hri.scenarios.loading import read_yaml as read
    return read(path)


def parse_overrides(overrides_yaml):
    """The raw mappings of ``--set`` YAML (one text, or a list of them), in the order to merge them, as the
    scenario loader reads them; a ValueError names the ``--set`` and the line of a syntax error."""
    from drake_hri.scenarios.loading import parse_override_texts as parse
    return parse(overrides_yaml)


def prepare_out_dir(out_dir):
    """``out_dir`` created and checked writable, or a ValueError naming it (as ``drake-hri run --out``)."""
    from drake_hri.scenarios.outputs import prepare_out_dir as prepare
    return prepare(out_dir)
