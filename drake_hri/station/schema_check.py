"""Checks YAML data against a dataclass schema before ``yaml_load_typed`` reads it, so that every mistake is
reported with the YAML path of the bad entry and what would be valid there::

    vehicles.astc.controller: unknown tag !Astcc (did you mean !Astc?); valid tags: !HoverCommand, !NearHover, ...
    duration_s: 'abc' is not a number; expected a number
    vehicles.astc.measurement.noise.sed: unknown key (did you mean seed?); valid keys at ...: position_m, ...
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import re
import typing


class SchemaError(ValueError):
    """A YAML entry that does not fit the schema; ``path`` is its dotted YAML path."""

    def __init__(self, path: str, message: str):
        self.path = path or "(top level)"
        self.message = message
        super().__init__(f"{self.path}: {message}")


def closest(word: str, choices) -> str:
    """" (did you mean X?)" for the closest of ``choices`` (difflib), or ""."""
    match = difflib.get_close_matches(str(word), [str(c) for c in choices], n=1, cutoff=0.6)
    return f" (did you mean {match[0]}?)" if match else ""


def _join(path: str, key) -> str:
    if isinstance(key, int):
        return f"{path}[{key}]"
    return f"{path}.{key}" if path else str(key)


def _type_name(tp) -> str:
    if typing.get_origin(tp) is typing.Union:
        options = [a for a in typing.get_args(tp) if a is not type(None)]
        return " or ".join(f"!{a.__name__}" for a in options) + " entries"
    return getattr(tp, "__name__", str(tp))


def _not_a_number(data, expected: str) -> str:
    """The message for a non-number. YAML 1.1 reads ``1e5`` and ``1.0e5`` as text (a float needs a '.' in the
    mantissa and a signed exponent, ``1.0e+5``): say so."""
    match = _TEXT_EXPONENT.match(data.strip()) if isinstance(data, str) else None
    if match is not None:
        mantissa, sign, digits = match.groups()
        written = f"{mantissa if '.' in mantissa else mantissa + '.0'}e{sign or '+'}{digits}"
        return (f"{_describe(data)} is text, not a number (YAML 1.1 reads a float only with a '.' in the mantissa "
                f"and a signed exponent); write {written}")
    return f"{_describe(data)} is not {expected}; expected {expected}"


_TEXT_EXPONENT = re.compile(r"^([+-]?\d+(?:\.\d*)?)[eE]([+-]?)(\d+)$")


def _describe(value) -> str:
    if isinstance(value, dict) and "_tag" in value:
        body = {k: v for k, v in value.items() if k != "_tag"}
        text = f"{value['_tag']} {body}"
    else:
        text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def check(schema, data, path: str = "") -> None:
    """Raises :class:`SchemaError` for the first entry of ``data`` (pydrake ``yaml_load`` output: mappings,
    lists, scalars; tags as ``_tag``) that does not fit ``schema``."""
    origin = typing.get_origin(schema)
    args = typing.get_args(schema)
    if origin is typing.Union:
        options = [a for a in args if a is not type(None)]
        if data is None:
            if len(options) < len(args):
                return
            raise SchemaError(path, "is empty; expected " + _expected_union(options))
        if len(options) == 1:
            return check(options[0], data, path)
        tag = data.get("_tag") if isinstance(data, dict) else None
        names = {f"!{a.__name__}": a for a in options}
        if tag is None:  # untagged means the first kind, as in Drake's YAML reader
            if not isinstance(data, dict):
                raise SchemaError(path, f"{_describe(data)} is not a mapping; expected one of the tags "
                                  f"{', '.join(names)} with its fields")
            return check(options[0], data, path)
        if tag not in names:
            raise SchemaError(path, f"unknown tag {tag}{closest(tag, names)}; valid tags: {', '.join(names)}")
        return check(names[tag], data, path)
    if origin in (list, typing.List, tuple, typing.Tuple):
        if not isinstance(data, list):
            raise SchemaError(path, f"{_describe(data)} is not a list; expected a list"
                              + (f" of {_type_name(args[0])}" if args else ""))
        item = args[0] if args else typing.Any
        for k, value in enumerate(data):
            check(item, value, _join(path, k))
        return
    if origin in (dict, typing.Dict):
        if not isinstance(data, dict) or "_tag" in data:
            raise SchemaError(path, f"{_describe(data)} is not a mapping; expected name: value pairs")
        for key, value in data.items():
            check(args[1] if args else typing.Any, value, _join(path, key))
        return
    if dataclasses.is_dataclass(schema):
        return _check_dataclass(schema, data, path)
    if schema is float or schema is typing.Any:
        if isinstance(data, bool) or not isinstance(data, (int, float)):
            raise SchemaError(path, _not_a_number(data, "a number"))
        if math.isnan(data):
            raise SchemaError(path, "is NaN; expected a number")
        if math.isinf(data) and not path.endswith("t_end_s"):
            raise SchemaError(path, f"is {data}; expected a finite number")
        return
    if schema is int:
        if isinstance(data, bool) or not isinstance(data, int):
            raise SchemaError(path, _not_a_number(data, "an integer") if isinstance(data, str) else
                              f"{_describe(data)} is not an integer; expected an integer")
        if not _INT64[0] <= data <= _INT64[1]:
            raise SchemaError(path, f"{data} does not fit in 64 bits; expected an integer in "
                              f"[{_INT64[0]}, {_INT64[1]}]")
        return
    if schema is bool:
        if not isinstance(data, bool):
            raise SchemaError(path, f"{_describe(data)} is not true or false")
        return
    if schema is str:
        if not isinstance(data, str):
            raise SchemaError(path, f"{_describe(data)} is not a string; expected text")
        return
    # Other classes (Drake's SimulatorConfig, ...): a mapping of their YAML fields.
    fields = getattr(schema, "__fields__", None)
    if fields is not None:
        if not isinstance(data, dict):
            raise SchemaError(path, f"{_describe(data)} is not a mapping; expected {_type_name(schema)} fields")
        names = [f.name for f in fields]
        types = {f.name: getattr(f, "type", typing.Any) for f in fields}
        for key, value in data.items():
            if key not in names:
                raise SchemaError(_join(path, key), f"unknown key{closest(key, names)}; valid keys: "
                                  f"{', '.join(names)}")
            check(types[key], value, _join(path, key))


#: The range of the integers Drake's YAML reader and the seeds accept.
_INT64 = (-2 ** 63, 2 ** 63 - 1)


def _expected_union(options) -> str:
    return "one of " + ", ".join(f"!{a.__name__}" for a in options)


def _check_dataclass(schema, data, path: str) -> None:
    if data is None:  # Drake's reader fills a mapping, never nothing: `key:` or `key: null`
        raise SchemaError(path, f"is empty; expected {schema.__name__} fields ("
                          + ", ".join(f.name for f in dataclasses.fields(schema)) + "), or {} for the defaults")
    if not isinstance(data, dict):
        raise SchemaError(path, f"{_describe(data)} is not a mapping; expected {schema.__name__} fields: "
                          + ", ".join(f.name for f in dataclasses.fields(schema)))
    hints = typing.get_type_hints(schema)
    fields = {f.name: f for f in dataclasses.fields(schema)}
    for key, value in data.items():
        if key == "_tag":
            continue
        if key not in fields:
            raise SchemaError(_join(path, key), f"unknown key{closest(key, fields)}; valid keys at "
                              f"{path or 'the top level'}: {', '.join(fields)}")
        check(hints[key], value, _join(path, key))
