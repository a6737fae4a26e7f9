"""The one validation vocabulary (armrl.params): at the edge and at construction."""

import re
from dataclasses import dataclass
from typing import ClassVar

import pytest

from armrl.errors import ParameterError
from armrl.params import Choice, Interval, build_params, validate_fields


@dataclass(frozen=True)
class Checked:
    rate: float = 0.5
    depth: int | None = None
    kind: str = "a"
    pair: tuple[float, int] = (0.5, 2)
    constraints: ClassVar = {"rate": Interval(0.0, 1.0, open_low=True),
                             "depth": Interval(1), "kind": Choice(("a", "b"))}

    def __post_init__(self) -> None:
        validate_fields(self, "Checked")


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"rate": 0.0}, "Checked: parameter 'rate': must be > 0.0, got 0.0"),
    ({"rate": 1.5}, "Checked: parameter 'rate': must be <= 1.0"),
    ({"depth": 0}, "Checked: parameter 'depth': must be >= 1, got 0"),
    ({"depth": 2.5}, "Checked: parameter 'depth': expected an integer"),
    ({"depth": True}, "Checked: parameter 'depth': expected an integer"),
    ({"kind": "c"}, "Checked: parameter 'kind': expected one of"),
    ({"pair": (1.0,)}, "Checked: parameter 'pair': expected 2 values, got 1"),
])
def test_construction_names_the_field(kwargs, message):
    with pytest.raises(ParameterError, match=re.escape(message)):
        Checked(**kwargs)


def test_strings_are_converted_and_none_is_allowed():
    checked = Checked(rate="0.25", depth="none")
    assert checked.rate == 0.25 and checked.depth is None
    assert Checked(pair="1.5, 3").pair == (1.5, 3)
    assert build_params(Checked, {"depth": "3"}, "stage 'x'").depth == 3
    with pytest.raises(ParameterError, match=r"stage 'x': parameter 'rate': must be > 0\.0"):
        build_params(Checked, {"rate": 0}, "stage 'x'")


def test_field_docs_read_attributes_entries_continuations_and_packed_names():
    from dataclasses import dataclass

    from armrl.params import field_docs, field_specs, first_sentence

    @dataclass(frozen=True)
    class Base:
        """Base.

        Attributes
        ----------
        a : the first; it goes on
            over two lines.
        b, c : shared text.
        """

        a: int = 1
        b: float | None = None
        c: tuple[int, ...] = (2, 3)

    @dataclass(frozen=True)
    class Child(Base):
        """Child.

        Attributes
        ----------
        mass : pen mass (kg); l1, l2 : link lengths (m).
        """

        mass: float = 0.1
        l1: float = 0.2
        l2: float = 0.3
        flag: bool = False

    docs = field_docs(Child)
    assert docs["a"] == "the first; it goes on over two lines."
    assert docs["b"] == docs["c"] == "shared text."
    assert docs["mass"] == "pen mass (kg)" and docs["l1"] == docs["l2"] == "link lengths (m)."
    assert "flag" not in docs
    assert first_sentence("iterations of Alg. 5.3 (see eq. 6.6). More.") == \
        "iterations of Alg. 5.3 (see eq. 6.6)."
    specs = {f.name: f for f in field_specs(Child, skip=("l2",))}
    assert "l2" not in specs and specs["b"].kind is float and specs["b"].help == "shared text."
    assert specs["c"].help == "shared text. [default: 2,3]"
    assert specs["flag"].help == "[default: false]"


def test_an_open_low_interval_without_a_lower_bound_is_just_unbounded_below():
    Interval(high=1.0, open_low=True).check("x", -1e9)  # raised TypeError before the fix
    with pytest.raises(ParameterError, match=re.escape("must be <= 1.0")):
        Interval(high=1.0, open_low=True).check("x", 2.0)
    with pytest.raises(ParameterError, match="must be > 0"):
        Interval(0.0, open_low=True).check("x", 0.0)
