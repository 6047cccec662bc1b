"""The declarative spec (openmm_mpc/scene/spec.py): one declaration gives validation, TOML, eq, repr, replace."""

import dataclasses

import numpy as np
import pytest
from openmm import unit

from openmm_mpc.scene.spec import (ANGLE, NANOMETER, PICOSECOND, Part, choice, flag, integer, number, part,
                                   quantity, tagged_from_dict)


class Inner(Part):
    """A toy nested part."""

    tag = ("kind", "inner")

    on: bool = flag(False, doc="A switch")


class Toy(Part):
    """A toy part with one field of every kind.

    Examples
    --------
    >>> Toy(1.0, 0.5)
    """

    length: float = quantity(NANOMETER, low=0.0, low_open=True, doc="A length")
    fraction: float = number(low=0.0, high=1.0, doc="A fraction")
    duration: float = quantity(PICOSECOND, None, low=0.0, optional=True, doc="A duration; None for none")
    angle: float = quantity(ANGLE, np.pi / 2, doc="An angle")
    count: int = integer(3, doc="A count")
    colour: str = choice(("red", "blue"), "red", doc="A colour")
    inner: Inner = part(Inner, doc="A nested part")


@pytest.mark.parametrize("changes, error, name", [
    (dict(length=0.0), ValueError, "length"),          # low_open: 0 itself is refused
    (dict(length="long"), TypeError, "length"),
    (dict(length=1.0 * unit.picosecond), TypeError, "length"),  # incompatible unit
    (dict(fraction=1.5), ValueError, "fraction"),
    (dict(fraction=True), TypeError, "fraction"),      # a bool is not a number here
    (dict(duration=-1.0), ValueError, "duration"),
    (dict(count=0), ValueError, "count"),
    (dict(count=2.0), ValueError, "count"),            # an integer, not an integral float
    (dict(colour="green"), ValueError, "colour"),
    (dict(inner=1), TypeError, "inner"),
])
def test_a_bad_value_is_refused_with_a_message_that_starts_with_the_field_name(changes, error, name):
    with pytest.raises(error, match=f"^{name}:"):
        Toy(**{"length": 1.0, "fraction": 0.5, **changes})


def test_bare_numbers_are_md_units_and_quantities_are_converted():
    toy = Toy(12 * unit.angstrom, 0.5, duration=2 * unit.femtosecond, angle=90 * unit.degree)
    assert toy.length == pytest.approx(1.2) and toy.duration == pytest.approx(0.002)
    assert toy.angle == pytest.approx(np.pi / 2)  # held in radians
    assert Toy(1.2, 0.5).length == 1.2


def test_toml_round_trip_with_unit_suffixes_degrees_and_a_nested_table():
    toy = Toy(1.2, 0.25, duration=0.5, count=4, colour="blue", inner=Inner(True))
    data = toy.to_dict()
    assert data == {"length_nm": 1.2, "fraction": 0.25, "duration_ps": 0.5, "angle_deg": pytest.approx(90.0),
                    "count": 4, "colour": "blue", "inner": {"kind": "inner", "on": True}}
    assert Toy.from_dict(data) == toy
    assert "duration_ps" not in Toy(1.2, 0.25).to_dict() and "inner" not in Toy(1.2, 0.25).to_dict()  # None: absent


def test_from_dict_names_the_section_and_the_unknown_or_missing_keys():
    with pytest.raises(ValueError, match=r"^toy: unknown keys \['length'\]"):
        Toy.from_dict({"length": 1.0, "fraction": 0.5}, "toy")  # the unit suffix is part of the key
    with pytest.raises(ValueError, match=r"^toy: missing keys \['fraction'\]"):
        Toy.from_dict({"length_nm": 1.0}, "toy")


def test_equality_repr_and_immutability():
    assert Toy(1.0, 0.5) == Toy(1.0 * unit.nanometer, 0.5)
    assert Toy(1.0, 0.5) != Toy(1.0, 0.6)
    text = repr(Toy(1.0, 0.5, inner=Inner()))
    assert text.startswith("Toy(length=1 nm, fraction=0.5, duration=None, angle=90 deg, count=3")
    assert "inner=Inner(on=False)" in text
    with pytest.raises(dataclasses.FrozenInstanceError):
        Toy(1.0, 0.5).length = 2.0


def test_replace_validates_again_and_refuses_unknown_names():
    toy = Toy(1.0, 0.5)
    assert toy.replace(count=7).count == 7 and toy.count == 3
    with pytest.raises(ValueError, match="^count:"):
        toy.replace(count=-1)
    with pytest.raises(TypeError, match=r"Toy.replace: unknown fields \['size'\]"):
        toy.replace(size=2.0)


def test_the_docstring_lists_each_field_with_its_unit_rule_and_default_before_the_examples():
    doc = Toy.__doc__
    assert doc.index("Parameters") < doc.index("Examples")
    assert "length : Quantity or float\n        A length (> 0 nm)." in doc
    assert "count : int\n        A count (>= 1; default 3)." in doc
    assert "duration : Quantity or float or None" in doc


def test_the_tag_picks_the_class():
    assert tagged_from_dict((Inner,), {"kind": "inner", "on": True}, "thing", "inner") == Inner(True)
    with pytest.raises(ValueError, match="^thing.kind: unknown"):
        tagged_from_dict((Inner,), {"kind": "outer"}, "thing", "inner")
