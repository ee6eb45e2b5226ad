"""Campaign files: what to vary, how to draw it, and the variants (one scenario run each).

A campaign is a YAML mapping (see the package docstring for the keys). :func:`load_campaign` reads and
checks it against the base scenario's typed config *before* anything runs: every varied path must name a
field of the config (``observer.gains_per_s``; an integer part indexes a list: ``force_N.0`` of a list of
numbers, ``disturbances.1.inward_N`` of a list of records written out in the campaign's ``set``), every
distribution must be well formed. :func:`variants` expands the grid times the
samples into :class:`Variant` objects that carry the YAML text merged over the base scenario.

Randomness: variant ``(grid_index, sample)`` gets ``random_seed`` from ``numpy.random.SeedSequence([seed,
sample])``, so every grid point sees the same draws and seeds for the same sample (paired comparisons), and
adding samples or grid values never changes an existing variant. Each random path draws from
``numpy.random.default_rng([random_seed, crc32(path)])``: adding a dimension leaves the others' draws alone.
"""

from __future__ import annotations

import copy
import dataclasses
import itertools
import json
import math
import pathlib
import typing
import zlib

import numpy as np

#: Where shipped campaigns live (``drake-hri sweep NAME`` finds NAME.yaml here).
CAMPAIGN_DIR = pathlib.Path(__file__).resolve().parents[2] / "scenarios" / "campaigns"
#: The results' row columns other than parameters and metrics, in table order around the parameters.
ID_COLUMNS = ("campaign", "grid_index", "sample", "random_seed")
STATUS_COLUMNS = ("status", "error", "wall_time_s", "worker")
KEYS = ("campaign", "description", "scenario", "set", "seed", "seed_path", "samples", "timeout_s", "grid",
        "random", "derived", "metrics", "group_by")
DISTRIBUTIONS = ("uniform", "normal", "choice")


@dataclasses.dataclass(frozen=True)
class Campaign:
    """A checked campaign.

    Attributes:
        campaign: its id (the file's stem unless given).
        scenario: the base scenario (name, ``file.yaml`` or ``file.yaml:name``).
        set: mapping merged over the base scenario's config for every variant (campaign ``set``, then the
            command line's ``--set``).
        seed: the campaign seed of every draw and variant seed.
        seed_path: the config field that receives each variant's ``random_seed`` (None: no seed field).
        samples: variants per grid point.
        timeout_s: wall-time limit of one run [s] (None: no limit).
        grid: {name: [values]} whose Cartesian product is run.
        random: {name: {kind: args}} drawn per sample.
        paths: {name: (path, ...)} for the parameters that set several config fields to one value (in the
            file: ``{values: [...], paths: [...]}`` in grid, ``{uniform: [...], paths: [...]}`` in random);
            any other parameter's name is its path.
        derived: {column: pandas expression} evaluated over each result row (see ``report``).
        metrics: the metrics (and derived columns) the summary shows; empty: every metric.
        group_by: parameter paths that split the summary into groups; default the grid's.
        description: free text.
    """

    campaign: str
    scenario: str
    set: dict
    seed: int
    seed_path: typing.Optional[str]
    samples: int
    timeout_s: typing.Optional[float]
    grid: dict
    random: dict
    derived: dict
    metrics: tuple
    group_by: tuple
    paths: dict = dataclasses.field(default_factory=dict)
    description: str = ""

    def parameters(self) -> typing.List[str]:
        """The varied parameters' names, grid first, in file order."""
        return list(self.grid) + list(self.random)

    def targets(self, name: str) -> typing.Tuple[str, ...]:
        """The config paths parameter ``name`` sets."""
        return tuple(self.paths.get(name, (name,)))

    def resolved(self) -> dict:
        """Everything that defines the rows (written as DIR/campaign.yaml)."""
        return {"campaign": self.campaign, "description": self.description, "scenario": self.scenario,
                "set": self.set, "seed": self.seed, "seed_path": self.seed_path, "samples": self.samples,
                "timeout_s": self.timeout_s,
                "grid": {k: {"values": v, "paths": list(self.paths[k])} if k in self.paths else v
                         for k, v in self.grid.items()},
                "random": {k: dict(v, paths=list(self.paths[k])) if k in self.paths else v
                           for k, v in self.random.items()},
                "derived": self.derived, "metrics": list(self.metrics), "group_by": list(self.group_by)}


@dataclasses.dataclass(frozen=True)
class Variant:
    """One scenario run of a campaign."""

    grid_index: int
    sample: int
    random_seed: int
    params: dict
    overrides_yaml: str

    @property
    def key(self) -> typing.Tuple[int, int]:
        return (self.grid_index, self.sample)


def find_campaign(name_or_path) -> pathlib.Path:
    """A campaign file: a path, or the name of one shipped in ``scenarios/campaigns``."""
    path = pathlib.Path(name_or_path)
    if path.suffix in (".yaml", ".yml"):
        if not path.is_file():
            raise ValueError(f"campaign file {str(path)!r} does not exist")
        return path
    shipped = CAMPAIGN_DIR / f"{name_or_path}.yaml"
    if not shipped.is_file():
        known = sorted(p.stem for p in CAMPAIGN_DIR.glob("*.yaml"))
        raise ValueError(f"unknown campaign {str(name_or_path)!r}; give a .yaml file or one of {known}")
    return shipped


def load_campaign(name_or_path, *, set_yaml: typing.Union[str, typing.Sequence[str]] = "",
                  samples: typing.Optional[int] = None, load_scenario=None) -> Campaign:
    """Reads and checks a campaign; ``set_yaml`` (``--set``: one YAML text, or a list merged in order) is
    merged over its ``set``.

    ``load_scenario(name, overrides_yaml)`` returns the base scenario's typed config (raising ValueError
    for bad keys or values); the default is the package's scenario adapter.
    """
    if load_scenario is None:
        from drake_hri.campaign.adapter import scenario_api
        load_scenario = lambda name, text: scenario_api(name, text, run=False)  # noqa: E731
    from drake_hri.campaign.adapter import parse_overrides, read_yaml
    path = find_campaign(name_or_path)
    data = read_yaml(path)
    if not isinstance(data, dict):
        raise ValueError(f"{path}: a campaign is a mapping with keys {KEYS}")
    unknown = sorted(set(data) - set(KEYS))
    if unknown:
        raise ValueError(f"{path}: unknown campaign key(s) {unknown}; allowed: {list(KEYS)}")
    if "scenario" not in data:
        raise ValueError(f"{path}: needs 'scenario' (the base scenario's name or file)")
    overlay = _mapping(data.get("set") or {}, "set")
    grid, random, paths = _parameters(_mapping(data.get("grid") or {}, "grid"),
                                      _mapping(data.get("random") or {}, "random"))
    for override in parse_overrides(set_yaml):
        overlay = deep_merge(overlay, override)
    campaign = Campaign(
        campaign=str(data.get("campaign", path.stem)),
        description=str(data.get("description", "")),
        scenario=str(data["scenario"]),
        set=overlay,
        seed=_int(data.get("seed", 0), "seed", low=0),
        seed_path=data.get("seed_path", "random_seed"),
        samples=_int(data.get("samples", 1) if samples is None else samples, "samples", low=1),
        timeout_s=_timeout(data.get("timeout_s")),
        grid=grid,
        random=random,
        paths=paths,
        derived={str(k): str(v) for k, v in _mapping(data.get("derived") or {}, "derived").items()},
        metrics=tuple(str(m) for m in data.get("metrics") or ()),
        group_by=tuple(str(g) for g in data.get("group_by", list(data.get("grid") or {}))),
    )
    base = load_scenario(campaign.scenario, json.dumps(campaign.set))
    targets = [t for name in campaign.parameters() for t in campaign.targets(name)]
    for path_ in targets + ([campaign.seed_path] if campaign.seed_path else []):
        field_value(base, path_)
    if campaign.seed_path in targets:
        raise ValueError(f"campaign path {campaign.seed_path!r}: the campaign sets it itself, each variant's seed "
                         "drawn from seed and its sample (seed_path); vary it with samples, or give seed_path: null "
                         "to set it yourself")
    clash = sorted(set(campaign.parameters()) & set(ID_COLUMNS + STATUS_COLUMNS))
    if clash:
        raise ValueError(f"campaign parameters {clash}: the results table has columns of those names; give the "
                         "parameter another name, with the path in its paths "
                         "(grid: {NAME: {values: [...], paths: [PATH]}})")
    twice = sorted({t for t in targets if targets.count(t) > 1})
    if twice:
        raise ValueError(f"campaign paths {twice} are set by more than one parameter")
    both = set(campaign.grid) & set(campaign.random)
    if both:
        raise ValueError(f"campaign parameters {sorted(both)} are both in grid and random")
    for p, values in campaign.grid.items():
        if not isinstance(values, list) or not values:
            raise ValueError(f"grid.{p} = {values!r}: must be a non-empty list of values")
    for p, spec in campaign.random.items():
        _check_distribution(p, spec)
    for g in campaign.group_by:
        if g not in campaign.parameters():
            raise ValueError(f"group_by {g!r}: not a varied parameter; varied: {campaign.parameters()}")
    return campaign


def variants(campaign: Campaign, base_config) -> typing.List[Variant]:
    """The grid (Cartesian product, file order) times ``samples`` variants, grid point by grid point."""
    grid_paths = list(campaign.grid)
    combos = list(itertools.product(*(campaign.grid[p] for p in grid_paths)))
    result = []
    for grid_index, combo in enumerate(combos):
        for sample in range(campaign.samples):
            seed = int(np.random.SeedSequence([campaign.seed, sample]).generate_state(1)[0] & 0x7FFFFFFF)
            params = dict(zip(grid_paths, combo))
            for p, spec in campaign.random.items():
                params[p] = draw(spec, np.random.default_rng([seed, zlib.crc32(p.encode())]))
            values = {t: v for p, v in params.items() for t in campaign.targets(p)}
            if campaign.seed_path:
                values[campaign.seed_path] = seed
            overrides = deep_merge(campaign.set, nested_overrides(values, base_config, campaign.set))
            result.append(Variant(grid_index=grid_index, sample=sample, random_seed=seed, params=params,
                                  overrides_yaml=json.dumps(overrides)))
    return result


def draw(spec: dict, rng: np.random.Generator):
    """One value of ``{uniform: [low, high]}``, ``{normal: [mean, std]}`` or ``{choice: [v, ...]}`` (low,
    high, mean and std may be lists: one draw per entry)."""
    (kind, args), = spec.items()
    if kind == "choice":
        return copy.deepcopy(args[int(rng.integers(len(args)))])
    a, b = (np.asarray(v, dtype=float) for v in args)
    value = np.asarray(rng.uniform(a, b) if kind == "uniform" else rng.normal(a, b))
    return value.tolist() if value.ndim else float(value)


def field_value(config, path: str):
    """The value at a dotted ``path`` of a typed config (dataclasses, dicts, lists of numbers), or
    ValueError naming the path and the valid names where it stops."""
    node, cls = config, type(config)
    parts = path.split(".")
    for i, part in enumerate(parts):
        here = ".".join(parts[:i]) or "the config"
        if dataclasses.is_dataclass(cls):
            names = [f.name for f in dataclasses.fields(cls)]
            if part not in names:
                raise ValueError(f"campaign path {path!r}: {part!r} is not a field of {here} "
                                 f"({cls.__name__}); its fields: {names}")
            hint = typing.get_type_hints(cls)[part]
            node = getattr(node, part) if node is not None else None
            cls = type(node) if node is not None else _optional_inner(hint)
        elif isinstance(node, dict):
            if part not in node:
                raise ValueError(f"campaign path {path!r}: {here} has no key {part!r}; its keys: {list(node)}")
            node = node[part]
            cls = type(node)
        elif isinstance(node, list) and part.isdigit():
            if int(part) >= len(node):
                raise ValueError(f"campaign path {path!r}: {here} has {len(node)} entries, no entry {part}")
            node = node[int(part)]
            cls = type(node)
        else:
            raise ValueError(f"campaign path {path!r}: {here} is a {type(node).__name__} value with no field "
                             f"{part!r}")
    return node


def nested_overrides(values: dict, base_config, raw_set: typing.Optional[dict] = None) -> dict:
    """{dotted path: value} as the nested mapping of a YAML override.

    A path through a list (an integer part: ``force_N.1``, ``disturbances.0.inward_N``) replaces the whole
    list: a copy of the one written in ``raw_set`` (the campaign's ``set``, raw YAML), else of the base
    config's (lists of numbers only), with the entry changed.
    """
    out: dict = {}
    for path, value in values.items():
        parts = path.split(".")
        first = next((i for i, p in enumerate(parts) if p.isdigit()), None)
        if first is None:
            _put(out, parts, value)
            continue
        head = parts[:first]
        items = _get(out, head)
        if items is None:
            raw = _get(raw_set or {}, head)
            if isinstance(raw, list):
                items = copy.deepcopy(raw)
            else:
                typed = field_value(base_config, ".".join(head))
                if not all(isinstance(v, (int, float)) for v in typed):
                    raise ValueError(f"campaign path {path!r}: {'.'.join(head)} is a list of records; write it "
                                     "out in the campaign's set to vary its entries")
                items = list(typed)
            _put(out, head, items)
        _put(items, parts[first:], value)
    return out


def deep_merge(base: dict, over: dict) -> dict:
    """``over`` merged into a copy of ``base``, mappings recursively, other values replaced."""
    out = copy.deepcopy(base)
    for k, v in over.items():
        out[k] = deep_merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


def _get(tree, parts):
    for p in parts:
        if isinstance(tree, list) and p.isdigit() and int(p) < len(tree):
            tree = tree[int(p)]
        elif isinstance(tree, dict) and p in tree:
            tree = tree[p]
        else:
            return None
    return tree


def _put(tree, parts, value):
    """Sets ``tree[parts[0]]...[parts[-1]] = value`` through mappings (created) and lists (by index)."""
    for p in parts[:-1]:
        tree = tree[int(p)] if isinstance(tree, list) else tree.setdefault(p, {})
    if isinstance(tree, list):
        tree[int(parts[-1])] = value
    else:
        tree[parts[-1]] = value


def _optional_inner(hint):
    args = [a for a in typing.get_args(hint) if a is not type(None)]
    return args[0] if len(args) == 1 else hint


def _check_distribution(path: str, spec):
    if not isinstance(spec, dict) or len(spec) != 1 or next(iter(spec)) not in DISTRIBUTIONS:
        raise ValueError(f"random.{path} = {spec!r}: must be one of {{uniform: [low, high]}}, "
                         "{normal: [mean, std]}, {choice: [values]}")
    (kind, args), = spec.items()
    if not isinstance(args, list) or (kind == "choice" and not args) or (kind != "choice" and len(args) != 2):
        raise ValueError(f"random.{path}.{kind} = {args!r}: needs "
                         + ("a non-empty list of values" if kind == "choice" else "two entries"))
    if kind != "choice":
        a, b = (np.asarray(v, dtype=float) for v in args)
        if a.shape != b.shape or not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
            raise ValueError(f"random.{path}.{kind} = {args!r}: two finite numbers or equal-length lists")
        if kind == "uniform" and not np.all(a <= b):
            raise ValueError(f"random.{path}.uniform = {args!r}: needs low <= high")
        if kind == "normal" and not np.all(b >= 0):
            raise ValueError(f"random.{path}.normal = {args!r}: needs std >= 0")


def _parameters(grid: dict, random: dict):
    """(grid {name: values}, random {name: {kind: args}}, paths {name: tuple}) of the file's entries."""
    paths = {}
    out_grid = {}
    for name, entry in grid.items():
        if isinstance(entry, dict):
            if set(entry) != {"values", "paths"}:
                raise ValueError(f"grid.{name} = {entry!r}: a list of values, or {{values: [...], paths: [...]}}")
            paths[name], entry = entry["paths"], entry["values"]
        out_grid[name] = entry
    out_random = {}
    for name, entry in random.items():
        if isinstance(entry, dict) and "paths" in entry:
            entry = dict(entry)
            paths[name] = entry.pop("paths")
        out_random[name] = entry
    for name, targets in paths.items():
        if not (isinstance(targets, list) and targets and all(isinstance(t, str) for t in targets)):
            raise ValueError(f"{name}.paths = {targets!r}: must be a non-empty list of config paths")
    return out_grid, out_random, {k: tuple(v) for k, v in paths.items()}


def _mapping(value, name: str) -> dict:
    if not isinstance(value, dict):
        raise ValueError(f"campaign {name} = {value!r}: must be a mapping")
    return value


def _int(value, name: str, *, low: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < low:
        raise ValueError(f"campaign {name} = {value!r}: must be an integer >= {low}")
    return value


def _timeout(value):
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not (math.isfinite(value)
                                                                              and value > 0):
        raise ValueError(f"campaign timeout_s = {value!r}: must be a number > 0 (or absent: no limit)")
    return float(value)
