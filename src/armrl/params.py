"""Validate stage parameters once, at the edge (STYLE: scikit-learn's parameter constraints).

A stage's parameters are a frozen dataclass.  Its ``constraints`` class
attribute is a declarative table ``{field: Interval(...) | Choice(...)}``;
:func:`build_params` turns a mapping (from YAML or the CLI) into an instance,
rejecting unknown keys, wrong types and out-of-range values with a
ParameterError that names the field.
"""

from __future__ import annotations

import dataclasses
import re
import types
import typing
from dataclasses import dataclass
from typing import Any, TypeVar

from armrl.errors import ParameterError

P = TypeVar("P")


@dataclass(frozen=True)
class Interval:
    """A number in ``[low, high]`` (either end may be None, meaning unbounded; ``low``
    itself excluded when ``open_low``)."""

    low: float | None = None
    high: float | None = None
    open_low: bool = False

    def check(self, where: str, value: Any) -> None:
        if self.open_low and value <= self.low:
            raise ParameterError(f"{where}: must be > {self.low}, got {value}")
        if self.low is not None and value < self.low:
            raise ParameterError(f"{where}: must be >= {self.low}, got {value}")
        if self.high is not None and value > self.high:
            raise ParameterError(f"{where}: must be <= {self.high}, got {value}")


@dataclass(frozen=True)
class Choice:
    """One of a fixed set of values."""

    values: tuple

    def check(self, where: str, value: Any) -> None:
        if value not in self.values:
            raise ParameterError(f"{where}: expected one of {list(self.values)}, got {value!r}")


@dataclass(frozen=True)
class Pattern:
    """A string matching a regular expression (``described`` in messages)."""

    regex: str
    described: str

    def check(self, where: str, value: Any) -> None:
        if not re.fullmatch(self.regex, value):
            raise ParameterError(f"{where}: expected {self.described}, got {value!r}")


def build_params(cls: type[P], values: dict[str, Any] | None, where: str) -> P:
    """An instance of the params dataclass ``cls`` from ``values``, checked.

    ``where`` prefixes every message (e.g. ``"stage 'random'"``).
    """
    values = dict(values or {})
    fields = {f.name: f for f in dataclasses.fields(cls)}
    unknown = sorted(set(values) - set(fields))
    if unknown:
        raise ParameterError(f"{where}: unknown parameter '{unknown[0]}' "
                             f"(known: {', '.join(fields)})")
    hints = typing.get_type_hints(cls)
    constraints = getattr(cls, "constraints", {})
    for name, value in values.items():
        values[name] = coerce(f"{where}: parameter '{name}'", hints[name], value)
        if name in constraints and values[name] is not None:
            constraints[name].check(f"{where}: parameter '{name}'", values[name])
    return cls(**values)


def validate_fields(params: Any, where: str) -> None:
    """Check a params dataclass instance against its type hints and ``constraints`` (for
    classes validated at construction, in ``__post_init__``): messages name
    ``where.field``; command-line strings are converted in place, as by :func:`build_params`."""
    hints = typing.get_type_hints(type(params))
    constraints = getattr(type(params), "constraints", {})
    for item in dataclasses.fields(params):
        name = f"{where}.{item.name}"
        value = coerce(name, hints[item.name], getattr(params, item.name))
        if item.name in constraints and value is not None:
            constraints[item.name].check(name, value)
        object.__setattr__(params, item.name, value)


def params_dict(params: Any) -> dict[str, Any]:
    """A params dataclass as a plain dict (for hashing and stage records)."""
    return dataclasses.asdict(params)


def coerce(where: str, hint: Any, value: Any) -> Any:
    """``value`` checked against a simple type hint (int, float, str, bool, X | None).

    Strings from the command line are converted (``"3"`` to 3, ``"true"`` to
    True, ``"none"`` to None where allowed); anything else must already have
    the right type.
    """
    args = typing.get_args(hint)
    if isinstance(hint, types.UnionType) or typing.get_origin(hint) is typing.Union:
        if type(None) in args and (value is None or (isinstance(value, str)
                                                     and value.lower() in ("none", "null"))):
            return None
        options = [a for a in args if a is not type(None)]
        return coerce(where, options[0], value) if len(options) == 1 else value
    if typing.get_origin(hint) is tuple:
        return _coerce_tuple(where, typing.get_args(hint)[0], value)
    if isinstance(value, str) and hint in _FROM_STRING:
        value = _FROM_STRING[hint](where, value)
    if hint is bool:
        if not isinstance(value, bool):
            raise ParameterError(f"{where}: expected true or false, got {value!r}")
        return value
    if hint is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ParameterError(f"{where}: expected an integer, got {value!r}")
        return value
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)) or value != value:
            raise ParameterError(f"{where}: expected a number, got {value!r}")
        return float(value)
    if hint is str:
        if not isinstance(value, str):
            raise ParameterError(f"{where}: expected a string, got {value!r}")
        return value
    return value


def _coerce_tuple(where: str, item: type, value: Any) -> tuple:
    """A tuple from a YAML list or a comma-separated CLI string (``"12,12"``)."""
    if isinstance(value, str):
        value = [v.strip() for v in value.split(",") if v.strip()]
    if not isinstance(value, (list, tuple)):
        raise ParameterError(f"{where}: expected a list, got {value!r}")
    return tuple(coerce(f"{where}[{i}]", item, v) for i, v in enumerate(value))


def _parse_number(kind: type) -> typing.Callable[[str, str], Any]:
    def parse(where: str, text: str) -> Any:
        try:
            return kind(text)
        except ValueError:
            name = "an integer" if kind is int else "a number"
            raise ParameterError(f"{where}: expected {name}, got {text!r}") from None
    return parse


def _parse_bool(where: str, text: str) -> bool:
    if text.lower() in ("true", "yes", "1", "on"):
        return True
    if text.lower() in ("false", "no", "0", "off"):
        return False
    raise ParameterError(f"{where}: expected true or false, got {text!r}")


_FROM_STRING = {int: _parse_number(int), float: _parse_number(float), bool: _parse_bool}
