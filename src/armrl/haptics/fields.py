"""Checking a frozen params dataclass on construction, with armrl.params' rules.

:func:`armrl.params.build_params` checks values coming from YAML or the
command line; :func:`validate_fields`, called from ``__post_init__``, makes
the same checks hold for a dataclass built directly in Python, and extends
them to tuple fields (``"0.05,0.07"`` or a list becomes a tuple) and nested
params dataclasses (a mapping becomes an instance).
"""

from __future__ import annotations

import dataclasses
import typing
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from armrl.errors import ParameterError
from armrl.params import Choice, Interval, build_params, coerce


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


def validate_fields(obj: Any, where: str) -> None:
    """Coerce every field of the frozen dataclass ``obj`` to its type hint and check it.

    Rules come from the class attribute ``constraints`` ({field: Interval |
    Choice | Items}).  Raises ParameterError naming ``where`` and the field.
    """
    hints = typing.get_type_hints(type(obj))
    constraints = getattr(obj, "constraints", {})
    for f in dataclasses.fields(obj):
        label = f"{where}: parameter '{f.name}'"
        value = _coerce(label, hints[f.name], getattr(obj, f.name))
        if f.name in constraints:
            constraints[f.name].check(label, value)
        object.__setattr__(obj, f.name, value)


def _coerce(label: str, hint: Any, value: Any) -> Any:
    if typing.get_origin(hint) is tuple:
        args = typing.get_args(hint)
        value = _split(label, value)
        if len(args) == 2 and args[1] is Ellipsis:
            kinds = [args[0]] * len(value)
        elif len(value) == len(args):
            kinds = list(args)
        else:
            raise ParameterError(f"{label}: expected {len(args)} values, got {len(value)}")
        return tuple(coerce(label, kind, v) for kind, v in zip(kinds, value, strict=True))
    if dataclasses.is_dataclass(hint):
        if isinstance(value, Mapping):
            return build_params(hint, dict(value), label)
        if not isinstance(value, hint):
            raise ParameterError(f"{label}: expected a mapping of {hint.__name__} fields, "
                                 f"got {value!r}")
        return value
    return coerce(label, hint, value)


def _split(where: str, value: Any) -> list | tuple:
    if isinstance(value, str):
        return [v.strip() for v in value.split(",") if v.strip()]
    if not isinstance(value, (list, tuple)):
        raise ParameterError(f"{where}: expected a list of values, got {value!r}")
    return value
