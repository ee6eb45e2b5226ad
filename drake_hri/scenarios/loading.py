"""The scenario catalogue: YAML files of named scenarios, found by name or path, typed and checked.

A catalogue file maps scenario names to :class:`~drake_hri.station.Scenario` mappings; several scenarios
share a file and its YAML anchors. The files shipped with the package are found first in
``$DRAKE_HRI_SCENARIO_PATH`` (``os.pathsep``-separated folders of ``*.yaml``), then in the package.
``load("name")``, ``load("file.yaml")`` (one scenario in it) or ``load("file.yaml:name")``.
"""

from __future__ import annotations

import dataclasses
import importlib.resources
import math
import os
import pathlib
import typing

import yaml
from pydrake.common.yaml import yaml_load

from drake_hri.params import load_dataclass
from drake_hri.station.scenario import Scenario
from drake_hri.station.schema_check import SchemaError, check, closest


@dataclasses.dataclass(frozen=True)
class ScenarioEntry:
    """A named scenario of a catalogue file: its raw YAML mapping (``_tag`` keys for tags)."""

    name: str
    path: pathlib.Path
    raw: typing.Any

    @property
    def legacy(self) -> bool:
        return isinstance(self.raw, dict) and "builder" in self.raw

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


def _read(path: pathlib.Path):
    if not path.is_file():
        raise ValueError(f"{path}: no such scenario file")
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as e:
        raise ValueError(f"{path}: cannot be read as UTF-8 text ({e})") from None
    try:
        data = yaml_load(data=text) if text.strip() else None
    except Exception as e:  # the YAML parser's own message carries the line and column
        raise ValueError(f"{path}: not valid YAML: {e}".replace("\n", " ")) from None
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
    """A scenario by name, ``file.yaml`` (holding one scenario) or ``file.yaml:name``."""
    text = str(name_or_path)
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
    if not text or not text.strip():
        return {}
    try:
        data = yaml_load(data=text)
    except Exception as e:
        raise ValueError(f"{where}: not valid YAML: {e}".replace("\n", " ")) from None
    if not isinstance(data, dict):
        raise ValueError(f"{where}: must be a YAML mapping of scenario keys, e.g. \"duration_s: 2.0\"; "
                         f"got {text!r}")
    return data


def load_raw(raw, *, where: str = "") -> Scenario:
    """A checked :class:`Scenario` from raw YAML data."""
    if not isinstance(raw, dict):
        raise ValueError(f"{where}: a scenario is a mapping of its keys; got {type(raw).__name__}")
    try:
        check(Scenario, raw)
        scenario = load_dataclass(Scenario, data=dump_raw(raw), defaults=Scenario())
    except SchemaError as e:
        raise ValueError(f"{where}{': ' if where else ''}{e}") from None
    except ValueError as e:
        raise ValueError(f"{where}{': ' if where else ''}{e}".replace("Scenario from YAML data: ", "")) from None
    validate(scenario, where)
    return scenario


def validate(scenario: Scenario, where: str = "") -> None:
    """Scenario-level checks: finite positive durations and periods, vehicles named."""
    prefix = f"{where}: " if where else ""
    if not (math.isfinite(scenario.duration_s) and scenario.duration_s > 0):
        raise ValueError(f"{prefix}duration_s: {scenario.duration_s!r}; must be a finite number of seconds > 0")
    if not (math.isfinite(scenario.log_period_s) and scenario.log_period_s > 0):
        raise ValueError(f"{prefix}log_period_s: {scenario.log_period_s!r}; must be a finite period > 0 s")
    for name, period in scenario.log_periods_s.items():
        if not (math.isfinite(period) and period > 0):
            raise ValueError(f"{prefix}log_periods_s.{name}: {period!r}; must be a finite period > 0 s")
    for name in scenario.vehicles:
        if not name or "/" in name:
            raise ValueError(f"{prefix}vehicles.{name!r}: a vehicle name must be non-empty without '/'")
    if not scenario.vehicles and scenario.analysis is None:
        raise ValueError(f"{prefix}vehicles: empty and no analysis; a scenario needs one or the other")


def load(name_or_path, overrides_yaml: str = "", **overrides) -> Scenario:
    """The typed, checked :class:`Scenario` of a catalogue entry with YAML overrides merged over it
    (``overrides_yaml="{duration_s: 2.0, random_seed: 7}"``; keyword arguments are top-level keys)."""
    entry = find(name_or_path) if not isinstance(name_or_path, ScenarioEntry) else name_or_path
    if entry.legacy:
        raise ValueError(f"scenario '{entry.name}' ({entry.path}) uses the retired builder format")
    raw = merge(entry.raw, parse_overrides(overrides_yaml))
    raw = merge(raw, dict(overrides))
    return load_raw(raw, where=f"scenario '{entry.name}'")
