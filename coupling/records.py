"""Typed, documented, range-checked configuration records.

A record is a frozen dataclass whose fields are declared with :func:`param`
(a leaf: number, integer, flag, choice or list, with unit, range and doc) or
as another record (a section).  :func:`from_mapping` builds a record from the
mapping of a TOML file and refuses, with one line naming the dotted field and
what is allowed, unknown keys, missing values, wrong types, NaN, infinities and
values out of range.  :func:`to_mapping` gives the canonical mapping back,
:func:`identity_mapping` the part of it that identifies a record (a field
declared ``neutral`` is left out at its default, so that adding an effect
which its default turns off keeps the identity of every existing record),
:func:`canonical_hash` the one identity of such a mapping,
:func:`load_toml` the one way a configuration file is read, and
:func:`limit_text` the one way a limit is printed in a message.
"""

from __future__ import annotations

import collections
import dataclasses
import decimal
import hashlib
import json
import math
import tomllib
import typing
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

REQUIRED = dataclasses.MISSING


class ConfigError(ValueError):
    """A configuration value that is not allowed; the message is one line."""


def param(
    default: Any = REQUIRED,
    *,
    unit: str,
    doc: str,
    low: float | None = None,
    high: float | None = None,
    low_open: bool = False,
    high_open: bool = False,
    choices: tuple | None = None,
    neutral: bool = False,
) -> Any:
    """Declare a leaf field of a record.

    Parameters
    ----------
    default
        The default value; omit for a required field.  Lists are copied.
    unit : str
        Unit of the value ("1" for dimensionless, "" for names and flags).
    doc : str
        What the value is.
    low, high : float, optional
        Allowed range of a number (or of each number of a list).
    low_open, high_open : bool
        Whether the bounds themselves are excluded.
    choices : tuple, optional
        The allowed values of a name (or of each item of a list).
    neutral : bool
        The default turns the field's effect off: at the default the field is
        left out of the record's identity (:func:`identity_mapping`).
    """
    meta = {
        "unit": unit,
        "doc": doc,
        "low": low,
        "high": high,
        "low_open": low_open,
        "high_open": high_open,
        "choices": choices,
        "neutral": neutral,
    }
    if isinstance(default, list):
        frozen = tuple(default)
        return dataclasses.field(default=frozen, metadata=meta)
    return dataclasses.field(default=default, metadata=meta)


def limit_text(value: float, *, upper: bool, digits: int = 6, accepted: Callable[[float], bool] | None = None) -> str:
    """A computed limit as a message prints it: rounded to the allowed side, so that the number printed, typed back,
    is accepted.

    ``value`` is rounded to ``digits`` significant digits down for an upper limit ("at most"), up for a lower one
    ("at least"): as a float, the printed number is then no further out than ``value`` (rounding to the nearest
    float keeps the order).  A check that computes with the typed value (``accepted``, given it, says whether it
    passes) can still refuse the limit itself by a rounding: the printed number then moves inward one unit of its
    last digit at a time until ``accepted`` says yes (at most 10 times).

    Parameters
    ----------
    value : float
        The limit.
    upper : bool
        An upper limit (values up to it are allowed), else a lower one.
    digits : int
        Significant digits.
    accepted : callable, optional
        Whether a value passes the check whose limit this is.

    Returns
    -------
    str
        The number, as ``%g`` would print it.

    Examples
    --------
    >>> limit_text(7.9999999, upper=True)  # %g prints 8
    '7.99999'
    >>> limit_text(math.exp(-2), upper=False, digits=4)  # 0.1353352...: %.4g prints 0.1353
    '0.1354'
    >>> d50 = 0.5 * (0.0125 + 0.025)  # 0.018750000000000003, and 8 * d50 is 0.15000000000000002
    >>> limit_text(8.0, upper=True, accepted=lambda w: w * d50 <= 0.15)
    '7.99999'
    """
    nearest = f"{value:.{digits}g}"
    if not math.isfinite(value) or (float(nearest) == value and (accepted is None or accepted(value))):
        return nearest  # the limit itself, printed exactly
    exact = decimal.Decimal(value)
    unit = decimal.Decimal(1).scaleb(exact.adjusted() - digits + 1)
    rounded = exact.quantize(unit, rounding=decimal.ROUND_FLOOR if upper else decimal.ROUND_CEILING)
    for _ in range(10):
        if accepted is None or accepted(float(rounded)):
            break
        rounded = rounded - unit if upper else rounded + unit
    return f"{float(rounded):.{digits}g}"


def _range_text(meta: Mapping[str, Any]) -> str:
    left = "(" if meta["low_open"] else "["
    right = ")" if meta["high_open"] else "]"
    low = "-inf" if meta["low"] is None else limit_text(meta["low"], upper=False)
    high = "inf" if meta["high"] is None else limit_text(meta["high"], upper=True)
    unit = f" {meta['unit']}" if meta["unit"] not in ("", "1") else ""
    return f"{left}{low}, {high}{right}{unit}"


def _check_number(name: str, value: Any, kind: type, meta: Mapping[str, Any]) -> float | int:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ConfigError(f"{name} must be a {'whole number' if kind is int else 'number'}; got {value!r}")
    if kind is int and not isinstance(value, int):
        raise ConfigError(f"{name} must be a whole number; got {value!r}")
    if not math.isfinite(value):
        raise ConfigError(f"{name} must be a finite number in {_range_text(meta)}; got {value!r}")
    low, high = meta["low"], meta["high"]
    too_low = low is not None and (value <= low if meta["low_open"] else value < low)
    too_high = high is not None and (value >= high if meta["high_open"] else value > high)
    if too_low or too_high:
        raise ConfigError(f"{name} must lie in {_range_text(meta)}; got {value!r}")
    return kind(value)


def _check_leaf(name: str, value: Any, kind: Any, meta: Mapping[str, Any]) -> Any:
    origin = typing.get_origin(kind)
    if origin is typing.Union or isinstance(kind, type(int | None)):
        options = [k for k in typing.get_args(kind) if k is not type(None)]
        if value is None and type(None) in typing.get_args(kind):
            return None
        errors = []
        for option in options:
            try:
                return _check_leaf(name, value, option, meta)
            except ConfigError as err:
                errors.append(str(err))
        raise ConfigError(errors[0])
    if origin is tuple:
        (item,) = {a for a in typing.get_args(kind) if a is not Ellipsis}
        if not isinstance(value, list | tuple):
            raise ConfigError(f"{name} must be a list; got {value!r}")
        return tuple(_check_leaf(f"{name}[{i}]", v, item, meta) for i, v in enumerate(value))
    if kind is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{name} must be true or false; got {value!r}")
        return value
    if kind is str:
        choices = meta["choices"]
        if choices is None:  # free text (a path): one line, never used in a deck
            if not isinstance(value, str) or not value or any(c in value for c in "\n\r\0"):
                raise ConfigError(f"{name} must be a non-empty, one-line string; got {value!r}")
            return value
        if not isinstance(value, str) or value not in choices:
            raise ConfigError(f"{name} must be one of {', '.join(map(repr, choices))}; got {value!r}")
        return value
    if kind in (int, float):
        return _check_number(name, value, kind, meta)
    raise TypeError(f"unsupported field type {kind!r} for {name}")


_DECLARED: dict[type, tuple[dict[str, dataclasses.Field], dict[str, Any]]] = {}


def _declared(cls: type) -> tuple[dict[str, dataclasses.Field], dict[str, Any]]:
    """The fields of a record type by name, and their resolved types (resolved once per type: it is costly)."""
    if cls not in _DECLARED:
        _DECLARED[cls] = {f.name: f for f in dataclasses.fields(cls)}, typing.get_type_hints(cls)
    return _DECLARED[cls]


def from_mapping(cls: type, data: Mapping[str, Any], prefix: str = "") -> Any:
    """Build the record ``cls`` from a (TOML) mapping, validating every value.

    Parameters
    ----------
    cls : type
        A dataclass whose fields are declared with :func:`param` or are records.
    data : mapping
        The values; missing optional ones take their defaults.
    prefix : str
        Dotted path of ``data`` in the whole configuration, for messages.

    Returns
    -------
    cls
        The record.

    Raises
    ------
    ConfigError
        One line naming the dotted field and what it may be.
    """
    if not isinstance(data, Mapping):
        raise ConfigError(f"{prefix.rstrip('.') or 'the configuration'} must be a table")
    fields, hints = _declared(cls)
    unknown = sorted(set(data) - set(fields))
    if unknown:
        raise ConfigError(f"unknown key {prefix}{unknown[0]}; allowed: {', '.join(fields)}")
    values = {}
    for name, field in fields.items():
        dotted = f"{prefix}{name}"
        kind: Any = hints[name]
        if isinstance(kind, type) and dataclasses.is_dataclass(kind):
            values[name] = from_mapping(kind, data.get(name, {}), f"{dotted}.")
        elif name in data:
            values[name] = _check_leaf(dotted, data[name], kind, field.metadata)
        elif field.default is REQUIRED:
            raise ConfigError(f"missing key {dotted} ({field.metadata['doc']}, {field.metadata['unit'] or 'name'})")
        else:
            values[name] = field.default
    return cls(**values)


def to_mapping(record: Any) -> dict[str, Any]:
    """The canonical mapping of a record: every field, defaults included, tuples as lists."""
    out: dict[str, Any] = {}
    for field in dataclasses.fields(record):
        value = getattr(record, field.name)
        if dataclasses.is_dataclass(value):
            out[field.name] = to_mapping(value)
        elif isinstance(value, tuple):
            out[field.name] = list(value)
        else:
            out[field.name] = value
    return out


def identity_mapping(record: Any) -> dict[str, Any]:
    """The mapping that identifies a record: :func:`to_mapping` without the ``neutral`` fields at their defaults.

    >>> import dataclasses
    >>> @dataclasses.dataclass(frozen=True)
    ... class Out:
    ...     interval: float = param(0.01, unit="s", doc="dump interval")
    ...     extra: bool = param(False, unit="", doc="an effect added later", neutral=True)
    >>> identity_mapping(Out()), identity_mapping(Out(extra=True))
    ({'interval': 0.01}, {'interval': 0.01, 'extra': True})
    """
    out: dict[str, Any] = {}
    for name, field in _declared(type(record))[0].items():
        value = getattr(record, name)
        if hasattr(type(value), "__dataclass_fields__"):  # a section (dataclasses.is_dataclass, without its cost)
            section = identity_mapping(value)
            if section or not _all_neutral(type(value)):  # a section of neutral fields at their defaults is left out
                out[name] = section
        elif field.metadata.get("neutral") and value == field.default:
            continue
        else:
            out[name] = list(value) if isinstance(value, tuple) else value
    return out


_ALL_NEUTRAL: dict[type, bool] = {}


def _all_neutral(cls: type) -> bool:
    """Whether every leaf of a record type is declared neutral (a property of the declaration: cached per type)."""
    if cls not in _ALL_NEUTRAL:
        fields, hints = _declared(cls)
        _ALL_NEUTRAL[cls] = all(
            _all_neutral(hints[name]) if dataclasses.is_dataclass(hints[name]) else bool(field.metadata.get("neutral"))
            for name, field in fields.items()
        )
    return _ALL_NEUTRAL[cls]


def describe(cls: type, prefix: str = "") -> list[tuple[str, str, str, str]]:
    """Rows ``(dotted name, unit, default, doc)`` for every leaf of a record type, for documentation."""
    rows = []
    hints = typing.get_type_hints(cls)
    for field in dataclasses.fields(cls):
        kind: Any = hints[field.name]
        if isinstance(kind, type) and dataclasses.is_dataclass(kind):
            rows += describe(kind, f"{prefix}{field.name}.")
            continue
        meta = field.metadata
        default = "required" if field.default is REQUIRED else repr(field.default)
        rows.append((f"{prefix}{field.name}", meta["unit"], default, meta["doc"]))
    return rows


def describe_markdown(cls: type, title: str) -> str:
    """The rows of :func:`describe` as a markdown page (the generated ``docs/scene-keys.md``)."""
    lines = [
        f"# {title}",
        "",
        "Generated by `wallimpact scene-keys --markdown`; do not edit (a test compares it with the code).",
        "",
        "| key | unit | default | meaning |",
        "|---|---|---|---|",
    ]
    for name, unit, default, doc in describe(cls):
        cells = [f"`{name}`", unit or "-", f"`{default}`", doc]
        lines.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
    return "\n".join(lines) + "\n"


def load_toml(path: str | Path, what: str = "configuration file") -> dict[str, Any]:
    """Read a TOML file, with one-line errors naming the file.

    Parameters
    ----------
    path : str or Path
        The file.
    what : str
        What the file is, for the message of a missing file.

    Returns
    -------
    dict
        The parsed tables.

    Raises
    ------
    ConfigError
        The file is missing, unreadable or not valid TOML.
    """
    path = Path(path)
    try:
        return tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as err:
        raise ConfigError(f"{path}: not valid TOML: {err}") from None
    except FileNotFoundError:
        raise ConfigError(f"{path}: no such {what}") from None
    except (IsADirectoryError, PermissionError, UnicodeDecodeError) as err:
        raise ConfigError(f"{path}: cannot read the {what}: {err}") from None


def canonical_hash(mapping: Mapping[str, Any]) -> str:
    """The identity of a canonical mapping: 16 hex digits of the SHA-256 of its sorted, compact JSON.

    Typed values make it canonical (``0.1`` and ``0.10`` are one float), so two
    records that are equal hash alike.

    >>> canonical_hash({"b": 1, "a": [0.1]}) == canonical_hash({"a": [0.10], "b": 1})
    True
    """
    return _digest(json.dumps(mapping, sort_keys=True, separators=(",", ":")))


def record_hash(record: Any) -> str:
    """``canonical_hash(identity_mapping(record))``, with the text of each section made once per distinct section.

    A campaign's cases share most of their sections (the very objects: see
    :func:`coupling.dem.scene.scene_with`), so the text of a section object
    is kept while it lives (by identity, not equality: ``-0.0 == 0.0`` but
    they are different texts).

    >>> import dataclasses
    >>> @dataclasses.dataclass(frozen=True)
    ... class Out:
    ...     interval: float = param(-0.0, unit="s", doc="dump interval")
    ...     fields: tuple = param(["id", "x"], unit="", doc="columns")
    ...     extra: bool = param(False, unit="", doc="an effect added later", neutral=True)
    >>> record_hash(Out()) == canonical_hash(identity_mapping(Out())) != record_hash(Out(interval=0.0))
    True
    """
    return _digest(_identity_text(record))


def _identity_text(record: Any) -> str:
    """The sorted, compact JSON of ``identity_mapping(record)``, its sections' texts taken from the cache."""
    fields = _declared(type(record))[0]
    parts = []
    for name in sorted(fields):
        value = getattr(record, name)
        if hasattr(type(value), "__dataclass_fields__"):
            text = _section_text(value)
            if text == "{}" and _all_neutral(type(value)):  # as identity_mapping: such a section is left out
                continue
        elif fields[name].metadata.get("neutral") and value == fields[name].default:
            continue
        else:
            text = json.dumps(list(value) if isinstance(value, tuple) else value, sort_keys=True, separators=(",", ":"))
        parts.append(f"{json.dumps(name)}:{text}")
    return "{" + ",".join(parts) + "}"


_TEXTS: collections.OrderedDict[int, tuple[Any, str]] = collections.OrderedDict()  # id -> (the object, its text)
_TEXTS_KEPT = 1024


def _section_text(record: Any) -> str:
    """The identity text of a section object, made once while the object is kept here (it cannot be reused)."""
    kept = _TEXTS.get(id(record))
    if kept is not None and kept[0] is record:
        _TEXTS.move_to_end(id(record))
        return kept[1]
    text = _identity_text(record)
    _TEXTS[id(record)] = (record, text)
    if len(_TEXTS) > _TEXTS_KEPT:
        _TEXTS.popitem(last=False)
    return text


def _digest(text: str) -> str:
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def flatten_keys(mapping: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """Dotted keys of a nested mapping.

    Parameters
    ----------
    mapping : Mapping
        The nested mapping; a value that is itself a mapping is flattened, anything else (a list too) is a leaf.
    prefix : str
        Put in front of every key (the recursion's path, ending in ``.``).

    Returns
    -------
    dict
        Every leaf by its dotted key, in the mapping's order.

    Examples
    --------
    >>> flatten_keys({"geometry": {"slope_deg": 40}, "seed": 1})
    {'geometry.slope_deg': 40, 'seed': 1}
    """
    out: dict[str, Any] = {}
    for key, value in mapping.items():
        if isinstance(value, Mapping):
            out.update(flatten_keys(value, f"{prefix}{key}."))
        else:
            out[f"{prefix}{key}"] = value
    return out
