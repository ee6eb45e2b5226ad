"""The scenario catalogue: YAML files of named scenarios, found by name or path, typed and checked.

A catalogue file maps scenario names to :class:`~drake_hri.station.Scenario` mappings; several scenarios
share a file and its YAML anchors. The files shipped with the package are found first in
``$DRAKE_HRI_SCENARIO_PATH`` (``os.pathsep``-separated folders of ``*.yaml``), then in the package.
``load("name")``, ``load("file.yaml")`` (one scenario in it) or ``load("file.yaml:name")``.
"""

from __future__ import annotations

import copy
import dataclasses
import importlib.resources
import math
import os
import pathlib
import re
import typing

import yaml
from pydrake.common.yaml import yaml_load

from drake_hri.params import load_dataclass
from drake_hri.station.scenario import Scenario
from drake_hri.station.schema_check import SchemaError, _describe, check, closest
from drake_hri.validation import is_seed, refuse_repeated_keys


class ScenarioError(ValueError):
    """A scenario that does not fit its schema: ``detail`` is ``"<yaml path>: <what is wrong>; <what would be
    valid>"``, ``where`` names the scenario (``"scenario 'hover'"``)."""

    def __init__(self, where: str, detail: str):
        self.where = where
        self.detail = detail
        super().__init__(f"{where}: {detail}" if where else detail)

    def cli_message(self) -> str:
        """The detail first (the YAML path leads), the scenario after it."""
        return f"{self.detail} [{self.where}]" if self.where else self.detail


#: "vehicles.q.observer: MomentumObserverParams.gains_per_s = [1, 2]: ..." (a dataclass' own check, wrapped
#: with its YAML path by params._from_twin) -> "vehicles.q.observer.gains_per_s = [1, 2]: ...".
_OWN_CHECK = re.compile(r"^(?P<path>[\w.\[\]'-]+): (?P<cls>[A-Z]\w*)\.(?P<field>[a-z_]\w*)(?P<rest>\W.*)$", re.S)


def _field_first(message: str) -> str:
    match = _OWN_CHECK.match(message)
    if match is None:
        return message
    return f"{match['path']}.{match['field']}{match['rest']}"


def yaml_syntax_error(where: str, error: Exception) -> ValueError:
    """``where:LINE:COLUMN: not valid YAML: <problem>`` from a YAML parser's error (line and column 1-based)."""
    mark = getattr(error, "problem_mark", None)
    problem = " ".join(str(p) for p in (getattr(error, "context", None), getattr(error, "problem", None)) if p)
    if mark is not None:
        return ValueError(f"{where}:{mark.line + 1}:{mark.column + 1}: not valid YAML: {problem or error}; "
                          "fix the syntax there")
    return ValueError(f"{where}: not valid YAML: {error}".replace("\n", " "))


@dataclasses.dataclass(frozen=True)
class ScenarioEntry:
    """A named scenario of a catalogue file: its raw YAML mapping (``_tag`` keys for tags).

    The entries of :func:`catalog` and :func:`entries_in` share the parsed file (read them, never change
    them); :func:`find` returns an entry with a copy of its mapping, the caller's to change."""

    name: str
    path: pathlib.Path
    raw: typing.Any

    @property
    def description(self) -> str:
        return str(self.raw.get("description", "")) if isinstance(self.raw, dict) else ""

    @property
    def thesis(self) -> str:
        return str(self.raw.get("thesis", "")) if isinstance(self.raw, dict) else ""


def package_catalog_dir() -> pathlib.Path:
    """The folder of the scenario files shipped with the package."""
    return pathlib.Path(str(importlib.resources.files("drake_hri.catalog")))


def scenario_dirs() -> typing.List[pathlib.Path]:
    dirs = [pathlib.Path(p) for p in os.environ.get("DRAKE_HRI_SCENARIO_PATH", "").split(os.pathsep) if p]
    return dirs + [package_catalog_dir()]


#: Parsed scenario files by path, with the (mtime, size) they were parsed at: every call of ``run`` finds its
#: scenario in the whole catalogue, and parsing every file again took longer than simulating ``hover``.
_PARSED: typing.Dict[pathlib.Path, typing.Tuple[typing.Tuple[int, int], dict]] = {}


def _read(path: pathlib.Path):
    """The mapping of one scenario file, as parsed (shared: read it, never change it)."""
    if not path.is_file():
        what = "is a folder" if path.is_dir() else "no such scenario file"
        raise ValueError(f"{path}: {what}; give a .yaml file of scenarios, a scenario name or FILE.yaml:NAME")
    stat = path.stat()
    stamp = (stat.st_mtime_ns, stat.st_size)
    key = path.resolve()
    cached = _PARSED.get(key)
    if cached is None or cached[0] != stamp:
        cached = _PARSED[key] = (stamp, _parse(path))
    return cached[1]


def parse_yaml(text: str, where: str):
    """YAML text read by Drake's reader (None when blank); a syntax error is :func:`yaml_syntax_error`, a key
    given twice in one mapping (which the reader would take the last of, silently) a ValueError naming both
    lines (:func:`~drake_hri.validation.refuse_repeated_keys`)."""
    if not text.strip():
        return None
    try:
        data = yaml_load(data=text)
    except Exception as e:  # noqa: BLE001 - every parser error is the text's syntax
        raise yaml_syntax_error(where, e) from None
    refuse_repeated_keys(text, where)
    return data


def read_yaml(path: pathlib.Path):
    """:func:`parse_yaml` of a file; a file that is not UTF-8 text is a ValueError naming it."""
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as e:
        raise ValueError(f"{path}: cannot be read as UTF-8 text ({e}); give a YAML text file") from None
    return parse_yaml(text, str(path))


def _parse(path: pathlib.Path) -> dict:
    data = read_yaml(path)
    if not isinstance(data, dict):
        raise ValueError(f"{path}: a scenario file maps scenario names to scenarios; found "
                         f"{type(data).__name__ if data is not None else 'nothing'}")
    return data


def entries_in(path: pathlib.Path) -> typing.List[ScenarioEntry]:
    """Every scenario of one file (names starting with '_' hold shared YAML anchors only)."""
    return [ScenarioEntry(name=str(name), path=path, raw=body) for name, body in _read(path).items()
            if not str(name).startswith("_")]


def catalog() -> typing.Dict[str, ScenarioEntry]:
    """Every scenario on the scenario path, by name (the first found wins)."""
    result = {}
    for d in scenario_dirs():
        for path in sorted(d.glob("*.yaml")):
            for entry in entries_in(path):
                result.setdefault(entry.name, entry)
    return result


def find(name_or_path: str) -> ScenarioEntry:
    """A scenario by name, ``file.yaml`` (holding one scenario) or ``file.yaml:name`` (its own copy)."""
    entry = _find_shared(str(name_or_path))
    return dataclasses.replace(entry, raw=copy.deepcopy(entry.raw))


def _find_shared(text: str) -> ScenarioEntry:
    path_part, _, child = text.rpartition(":") if ".yaml:" in text else (text, "", "")
    if path_part.endswith((".yaml", ".yml")):
        entries = entries_in(pathlib.Path(path_part))
        names = [e.name for e in entries]
        if child:
            if child not in names:
                raise ValueError(f"{path_part}: no scenario '{child}'{closest(child, names)}; "
                                 f"it holds: {', '.join(names)}")
            return entries[names.index(child)]
        if len(entries) != 1:
            raise ValueError(f"{text}: holds {len(entries)} scenarios; name one as '{path_part}:NAME' "
                             f"({', '.join(names)})")
        return entries[0]
    entries = catalog()
    if text not in entries:
        raise ValueError(f"unknown scenario '{text}'{closest(text, entries)}; `drake-hri list` shows all "
                         f"{len(entries)}")
    return entries[text]


# --------------------------------------------------------------------------------------------------
# Typed loading with overrides
# --------------------------------------------------------------------------------------------------
def merge(base, override):
    """``override`` merged into ``base`` (raw YAML): mappings key by key, a tagged mapping with a new tag or
    any other value replaces; an untagged mapping merged into a tagged one keeps its tag."""
    if isinstance(base, dict) and isinstance(override, dict):
        if "_tag" in override and override.get("_tag") != base.get("_tag"):
            return override
        out = dict(base)
        for key, value in override.items():
            out[key] = merge(base[key], value) if key in base else value
        return out
    return override


class _Dumper(yaml.SafeDumper):
    pass


def _represent(dumper, data):
    if "_tag" in data:
        body = {k: v for k, v in data.items() if k != "_tag"}
        return dumper.represent_mapping(data["_tag"], body)
    return dumper.represent_dict(data)


def _represent_float(dumper, value):
    if math.isinf(value):
        return dumper.represent_scalar("tag:yaml.org,2002:float", ".inf" if value > 0 else "-.inf")
    if math.isnan(value):
        return dumper.represent_scalar("tag:yaml.org,2002:float", ".nan")
    return dumper.represent_scalar("tag:yaml.org,2002:float", repr(float(value)))


_Dumper.add_representer(dict, _represent)
_Dumper.add_representer(float, _represent_float)


def dump_raw(raw) -> str:
    """YAML text of raw data (``_tag`` keys become tags; floats round-trip exactly)."""
    return yaml.dump(raw, Dumper=_Dumper, sort_keys=False, default_flow_style=None, width=110)


def parse_overrides(text: str, *, where: str = "--set"):
    """The raw mapping of YAML override text (``"duration_s: 2.0"``), or ValueError."""
    if text is not None and not isinstance(text, str):
        raise ValueError(f"{where}: {text!r} is not YAML text; give a string such as \"duration_s: 2.0\"")
    if not text or not text.strip():
        return {}
    data = parse_yaml(text, where)
    if not isinstance(data, dict):
        raise ValueError(f"{where}: must be a YAML mapping of scenario keys, e.g. \"duration_s: 2.0\"; "
                         f"got {text!r}")
    return data


def parse_override_texts(overrides_yaml) -> typing.List[dict]:
    """The raw mappings of YAML overrides, in the order to merge them: ``overrides_yaml`` is one text or a list
    of them (``--set`` given several times: ``--set #1``, ``--set #2``, ... in the errors); ValueError as
    :func:`parse_overrides`."""
    if not isinstance(overrides_yaml, (list, tuple)):
        return [parse_overrides(overrides_yaml)]
    return [parse_overrides(text, where="--set" if len(overrides_yaml) == 1 else f"--set #{k}")
            for k, text in enumerate(overrides_yaml, 1)]


def load_raw(raw, *, where: str = "") -> Scenario:
    """A checked :class:`Scenario` from raw YAML data."""
    if not isinstance(raw, dict):
        raise ScenarioError(where, f"(top level): {type(raw).__name__} found; a scenario is a mapping of its keys "
                            f"({', '.join(f.name for f in dataclasses.fields(Scenario))})")
    try:
        check(Scenario, raw)
        scenario = load_dataclass(Scenario, data=dump_raw(raw), defaults=Scenario())
    except SchemaError as e:
        raise ScenarioError(where, str(e)) from None
    except ValueError as e:
        raise ScenarioError(where, _field_first(str(e).replace("Scenario from YAML data: ", ""))) from None
    validate(scenario, where)
    return scenario


def validate(scenario: Scenario, where: str = "") -> None:
    """Scenario-level checks: finite positive durations and periods the simulator's clock can resolve, log
    sizes that fit in memory, vehicles named."""
    def fail(detail):
        raise ScenarioError(where, detail)

    duration, config = scenario.duration_s, scenario.simulator_config
    if not (math.isfinite(duration) and duration > 0):
        fail(f"duration_s: {duration!r}; must be a finite number of seconds > 0")
    from pydrake.systems.analysis import GetIntegrationSchemes
    schemes = GetIntegrationSchemes()
    if config.integration_scheme not in schemes:
        fail(f"simulator_config.integration_scheme: unknown {config.integration_scheme!r}"
             f"{closest(config.integration_scheme, schemes)}; valid: {', '.join(schemes)}")
    for field, strict in (("max_step_size", True), ("accuracy", True), ("target_realtime_rate", False)):
        value = getattr(config, field)
        if not (math.isfinite(value) and (value > 0 if strict else value >= 0)):
            fail(f"simulator_config.{field}: {value!r}; must be a finite number {'>' if strict else '>='} 0")
    if not (math.isfinite(config.start_time) and 0 <= config.start_time < duration):
        fail(f"simulator_config.start_time: {config.start_time!r}; must be a finite time in [0, duration_s = "
             f"{duration!r}) s")
    # Past t = max_step / eps, t + max_step == t in double precision: the simulator's clock would stop.
    step = config.max_step_size
    if duration * _EPS >= step:
        fail(f"duration_s: {duration!r}; must be < max_step_size / 2.2e-16 = {step / _EPS:.3g} s (beyond it the "
             "simulator's clock cannot advance by one step)")
    if duration / step > MAX_STEPS:
        fail(f"simulator_config.max_step_size: {step!r} over duration_s {duration!r} means at least "
             f"{duration / step:.3g} integrator steps; must be >= duration_s / {MAX_STEPS:.0e} = "
             f"{duration / MAX_STEPS:.3g} s (the 1 kHz loops step at 1e-3 s)")
    periods = {"log_period_s": scenario.log_period_s,
               **{f"log_periods_s.{name}": p for name, p in scenario.log_periods_s.items()}}
    if scenario.fast_logs:
        periods["fast_log_period_s"] = scenario.fast_log_period_s
    for field, period in periods.items():
        if not (math.isfinite(period) and period > 0):
            fail(f"{field}: {period!r}; must be a finite period > 0 s")
        if duration / period > MAX_LOG_SAMPLES:
            fail(f"{field}: {period!r} over duration_s {duration!r} logs {duration / period:.3g} samples per "
                 f"signal; must be >= duration_s / {MAX_LOG_SAMPLES:.0e} = {duration / MAX_LOG_SAMPLES:.3g} s")
    if not is_seed(scenario.random_seed):
        fail(f"random_seed: {scenario.random_seed!r}; must be an integer in [0, 2**32 - 1]")
    for name in scenario.vehicles:
        if not name or "/" in name:
            fail(f"vehicles.{name!r}: a vehicle name must be non-empty without '/'")
    if not scenario.vehicles and scenario.analysis is None:
        fail("vehicles: empty and no analysis; a scenario needs one or the other")


#: Most samples a log may hold (a 12-column state log of that many samples takes about 1 GB).
MAX_LOG_SAMPLES = 10_000_000
#: Most integrator steps a run's max_step_size may ask for (at the loops' cost per step, about an hour of CPU).
MAX_STEPS = 100_000_000
_EPS = 2.220446049250313e-16


def _refuse_new_vehicles(raw: dict, override: dict, name: str) -> None:
    """ScenarioError unless every vehicle an override names is one of the scenario's: merged, a misspelt name
    would add a vehicle with the default loop beside the one meant, without a word."""
    vehicles, have = override.get("vehicles"), raw.get("vehicles")
    have = list(have) if isinstance(have, dict) else []
    for key in vehicles if isinstance(vehicles, dict) else ():
        if key not in have:
            raise ScenarioError(f"scenario '{name}'", f"vehicles.{key}: no such vehicle{closest(key, have)}; the "
                                f"scenario has {', '.join(have) or 'none'}; an override changes those (a new "
                                "vehicle goes in a scenario file of its own)")


def load(name_or_path, overrides_yaml: typing.Union[str, typing.Sequence[str]] = "", **overrides) -> Scenario:
    """The typed, checked :class:`Scenario` of a catalogue entry with YAML overrides merged over it
    (``overrides_yaml="{duration_s: 2.0, random_seed: 7}"``, or a list of such texts merged in order, as
    ``--set`` given several times; keyword arguments are top-level keys, merged last)."""
    entry = find(name_or_path) if not isinstance(name_or_path, ScenarioEntry) else name_or_path
    try:
        texts = parse_override_texts(overrides_yaml)
    except ValueError as e:
        raise ScenarioError(f"scenario '{entry.name}'", str(e)) from None
    if not isinstance(entry.raw, dict):
        raise ScenarioError(f"scenario '{entry.name}'", f"(top level): {_describe(entry.raw)} found in {entry.path}; "
                            "a scenario is a mapping of its keys (description, duration_s, vehicles, analysis, ...)")
    raw = entry.raw
    for override in texts:
        _refuse_new_vehicles(raw, override, entry.name)
        raw = merge(raw, override)
    raw = merge(raw, dict(overrides))
    return load_raw(raw, where=f"scenario '{entry.name}'")
