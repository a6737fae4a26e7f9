"""Validate stage parameters once, at the edge (as scikit-learn's parameter constraints do).

A stage's parameters are a frozen dataclass.  Its ``constraints`` class
attribute is a declarative table ``{field: Interval(...) | Choice(...)}``;
:func:`build_params` turns a mapping (from YAML or the CLI) into an instance,
rejecting unknown keys, wrong types and out-of-range values with a
ParameterError that names the field.
"""

from __future__ import annotations

import dataclasses
import math
import re
import types
import typing
from collections.abc import Iterable, Mapping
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
        if self.low is not None and self.open_low and value <= self.low:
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


@dataclass(frozen=True)
class Items:
    """A tuple of at least ``min_len`` items of type ``kind``, each satisfying ``rule``.

    A comma-separated string (from the command line) is split first.
    """

    rule: Interval | Choice | None = None
    min_len: int = 1
    kind: type = float

    def check(self, where: str, value: tuple | list | str) -> None:
        items = _split(where, value)
        if len(items) < self.min_len:
            raise ParameterError(f"{where}: needs at least {self.min_len} value(s), got "
                                 f"{len(items)}")
        for item in items:
            item = coerce(where, self.kind, item)
            if self.rule is not None:
                self.rule.check(where, item)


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


def validate_fields(obj: Any, where: str) -> None:
    """Coerce every field of the frozen dataclass ``obj`` to its type hint and check it
    against the class's ``constraints`` (for classes checked on construction, from
    ``__post_init__``: the same rules as :func:`build_params` then hold for an instance
    built directly in Python).  Raises ParameterError naming ``where`` and the field."""
    hints = typing.get_type_hints(type(obj))
    constraints = getattr(obj, "constraints", {})
    for f in dataclasses.fields(obj):
        label = f"{where}: parameter '{f.name}'"
        value = coerce(label, hints[f.name], getattr(obj, f.name))
        if f.name in constraints and value is not None:
            constraints[f.name].check(label, value)
        object.__setattr__(obj, f.name, value)


@dataclass(frozen=True)
class FieldSpec:
    """A params field as an option sees it (the command line's options are made of these).

    Attributes
    ----------
    name : the field; kind : its type without ``None`` (int, float, str, bool, a tuple).
    default : the dataclass default; choices : the allowed strings, if a Choice says so.
    help : the docstring's first sentence, with the default.
    """

    name: str
    kind: Any
    default: Any
    choices: tuple[str, ...] | None
    help: str


def field_specs(cls: type, skip: Iterable[str] = ()) -> list[FieldSpec]:
    """The fields of the params dataclass ``cls`` (but ``skip`` and nested params), in order."""
    hints, docs = typing.get_type_hints(cls), field_docs(cls)
    rules = getattr(cls, "constraints", {})
    out = []
    for f in dataclasses.fields(cls):
        if f.name in skip or dataclasses.is_dataclass(hints[f.name]):
            continue
        default = f.default if f.default is not dataclasses.MISSING else f.default_factory()
        rule = rules.get(f.name)
        choices = rule.values if isinstance(rule, Choice) and all(
            isinstance(v, str) for v in rule.values) else None
        shown = "" if default is None else f" [default: {_shown(default)}]"
        out.append(FieldSpec(f.name, _optional_of(hints[f.name]), default, choices,
                             (first_sentence(docs.get(f.name, "")) + shown).strip()))
    return out


def _optional_of(hint: Any) -> Any:
    """``X`` for ``X | None``, else the hint itself."""
    if isinstance(hint, types.UnionType) or typing.get_origin(hint) is typing.Union:
        return next(a for a in typing.get_args(hint) if a is not type(None))
    return hint


def _shown(value: Any) -> str:
    if isinstance(value, tuple):
        return ",".join(map(str, value)) or "none"
    return str(value).lower() if isinstance(value, bool) else str(value)


def field_docs(cls: type) -> dict[str, str]:
    """Each field's text in the numpydoc ``Attributes`` sections of ``cls`` and its bases.

    An entry is ``name : text`` (or ``a, b : text`` for several fields), continued
    on more indented lines.  Where a subclass documents a field again, its text wins.
    """
    docs: dict[str, str] = {}
    for klass in reversed(cls.__mro__):
        docs.update(_attributes(klass.__dict__.get("__doc__") or ""))
    return docs


def first_sentence(text: str) -> str:
    """The text up to its first full stop outside parentheses (for one-line help)."""
    depth = 0
    for i, ch in enumerate(text):
        depth += {"(": 1, ")": -1}.get(ch, 0)
        if ch == "." and depth == 0 and _SENTENCE_END.match(text, i + 1):
            return text[: i + 1]
    return text


def _attributes(doc: str) -> dict[str, str]:
    lines = doc.expandtabs().splitlines()
    heads = [i for i, line in enumerate(lines[:-1])
             if line.strip() == "Attributes" and set(lines[i + 1].strip()) == {"-"}]
    out: dict[str, str] = {}
    if not heads:
        return out
    names: list[str] = []
    base = None
    for line in lines[heads[0] + 2:]:
        if not line.strip():
            break
        indent = len(line) - len(line.lstrip())
        entry = _ENTRY.match(line.strip())
        if entry and (base is None or indent == base):
            base = indent
            names = [n.strip() for n in entry.group(1).split(",")]
            out.update(dict.fromkeys(names, entry.group(2).strip()))
        elif names and indent > (base or 0):
            for n in names:
                out[n] += " " + line.strip()
        else:
            break
    return _unpack({k: " ".join(_ROLE.sub(r"\1", v).replace("``", "").split())
                    for k, v in out.items()})


def _unpack(docs: dict[str, str]) -> dict[str, str]:
    """Split entries packed on one line (``mass : pen mass (kg); l1, l2 : link lengths``)."""
    out = {}
    for names, text in docs.items():
        parts = _PACKED.split(text)
        out[names] = parts[0].rstrip(";").strip()
        for more, rest in zip(parts[1::2], parts[2::2], strict=True):
            out.update(dict.fromkeys([n.strip() for n in more.split(",")],
                                     rest.rstrip(";").strip()))
    return out


_ROLE = re.compile(r":\w+:`~?([^`]+)`")  # :data:`armrl.envs.STARTS` -> armrl.envs.STARTS
_SENTENCE_END = re.compile(r"$|\s+[A-Z(]")
_PACKED = re.compile(r";\s+([a-z_]\w*(?:,\s*[a-z_]\w*)*)\s+:\s+")
_ENTRY = re.compile(r"^([A-Za-z_]\w*(?:\s*,\s*[A-Za-z_]\w*)*)\s+:\s+(.*)$")


IF_SET = {"recorded": "if set"}
"""Field metadata (``field(default=None, metadata=IF_SET)``) of a parameter added after
runs were recorded: at its default it is left out of :func:`params_dict`, so that it
changes no stage key, record, lock or artifact sidecar of a run that does not use it."""


RUNTIME = {"recorded": "never"}
"""Field metadata of a parameter that changes how fast a result comes and never the
result (threads): never in :func:`params_dict`, so that no stage key, record, lock or
sidecar depends on the machine it ran on."""


def params_dict(params: Any) -> dict[str, Any]:
    """A params dataclass as a plain dict (for hashing and stage records), without the
    :data:`IF_SET` fields left at their default and without the :data:`RUNTIME` ones."""
    out = dataclasses.asdict(params)
    for f in dataclasses.fields(params):
        recorded = f.metadata.get("recorded")
        if recorded == "never" or (recorded == "if set" and out[f.name] == f.default):
            del out[f.name]
    return out


def coerce(where: str, hint: Any, value: Any) -> Any:
    """``value`` checked against a simple type hint (int, float, str, bool, X | None).

    Strings from the command line are converted (``"3"`` to 3, ``"true"`` to
    True, ``"none"`` to None where allowed); anything else must already have
    the right type.  A float must be finite: NaN and infinities (``inf``, YAML's
    ``.inf``) are refused here, at the edge, for every params field and environment
    parameter.
    """
    args = typing.get_args(hint)
    if isinstance(hint, types.UnionType) or typing.get_origin(hint) is typing.Union:
        if type(None) in args and (value is None or (isinstance(value, str)
                                                     and value.lower() in ("none", "null"))):
            return None
        options = [a for a in args if a is not type(None)]
        return coerce(where, options[0], value) if len(options) == 1 else value
    if typing.get_origin(hint) is tuple:
        return _coerce_tuple(where, typing.get_args(hint), value)
    if dataclasses.is_dataclass(hint):
        if isinstance(value, Mapping):
            return build_params(hint, dict(value), where)
        if not isinstance(value, hint):
            raise ParameterError(f"{where}: expected a mapping of {hint.__name__} fields, "
                                 f"got {value!r}")
        return value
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
        if not math.isfinite(value):  # inf and 1e309: a NaN later, or a diverged learner
            raise ParameterError(f"{where}: expected a finite number, got {value!r}")
        return float(value)
    if hint is str:
        if not isinstance(value, str):
            raise ParameterError(f"{where}: expected a string, got {value!r}")
        return value
    return value


def _coerce_tuple(where: str, args: tuple, value: Any) -> tuple:
    """A tuple from a YAML list or a comma-separated CLI string (``"12,12"``), for
    ``tuple[X, ...]`` or a fixed ``tuple[X, Y]``."""
    value = _split(where, value)
    if len(args) == 2 and args[1] is Ellipsis:
        kinds = [args[0]] * len(value)
    elif len(value) == len(args):
        kinds = list(args)
    else:
        raise ParameterError(f"{where}: expected {len(args)} values, got {len(value)}")
    return tuple(coerce(f"{where}[{i}]", kind, v)
                 for i, (kind, v) in enumerate(zip(kinds, value, strict=True)))


def _split(where: str, value: Any) -> list | tuple:
    if isinstance(value, str):
        return [v.strip() for v in value.split(",") if v.strip()]
    if not isinstance(value, (list, tuple)):
        raise ParameterError(f"{where}: expected a list, got {value!r}")
    return value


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


def available_memory() -> int | None:
    """Bytes of memory this machine can give now (Linux ``MemAvailable``; else the free
    physical pages), or None where neither is known."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        import os

        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return None


def check_memory(estimate: float, what: str) -> None:
    """Refuse, before the computation, settings whose main arrays alone (``estimate``
    bytes, an estimate from the settings) would not fit in the memory available now: one
    line naming the options, instead of a MemoryError or the kernel's kill later."""
    free = available_memory()
    if free is not None and estimate > free:
        raise ParameterError(f"{what}: needs about {estimate / 2**30:,.1f} GiB of memory "
                             f"(estimated), more than the {free / 2**30:,.1f} GiB available; "
                             "ask for less")


MAX_RUN_SECONDS = 30 * 24 * 3600.0
"""The longest computation a command starts: settings whose lower-bound time estimate
passes it (a month) are refused (:func:`check_time`)."""


def check_time(estimate_s: float, what: str) -> None:
    """Refuse, before the computation, settings that would run for more than
    :data:`MAX_RUN_SECONDS` even at ``estimate_s``, a lower bound of their time (a count
    option given far too large: the run would only ever be killed)."""
    if estimate_s > MAX_RUN_SECONDS:
        raise ParameterError(f"{what}: would take at least {estimate_s / 86400:,.0f} days "
                             "(estimated), more than a month; ask for less")
