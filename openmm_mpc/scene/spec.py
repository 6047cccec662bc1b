"""Declarative scene parts: each field is declared once, and everything else follows from it.

A part is a frozen :mod:`dataclasses` class deriving from :class:`Part`; each of its fields is
declared with one of the helpers below (:func:`quantity`, :func:`integer`, :func:`number`,
:func:`vector`, :func:`flag`, :func:`choice`, :func:`component`, :func:`part`), which records the field's unit,
bounds or allowed values, TOML key, default and description. From that one declaration the part
gets its validation (messages start with the field's name), its TOML form (:meth:`Part.to_dict`,
:meth:`Part.from_dict`), equality, ``repr``, :meth:`Part.replace` and the ``Parameters`` section
of its docstring. Rules that tie several fields together go in the part's ``_check`` method, and
nowhere else.

Examples
--------
>>> class Spring(Part):
...     '''A harmonic spring.'''
...     length: float = quantity(NANOMETER, low=0.0, low_open=True, doc="Rest length")
...     count: int = integer(1, doc="How many")
>>> Spring(0.5)
Spring(length=0.5 nm, count=1)
>>> Spring(0.5).to_dict()
{'length_nm': 0.5, 'count': 1}
"""

import dataclasses
import numbers
import typing

from openmm import unit

from openmm_mpc._units import require_int, to_md, to_md_array

MISSING = dataclasses.MISSING


@dataclasses.dataclass(frozen=True)
class Unit:
    """A field's unit: the MD unit values are held in, how messages write it, its TOML key suffix,
    and the unit the TOML file holds it in (default: the MD unit)."""

    md: object
    text: str
    suffix: str
    toml: object = None

    def to_toml(self, value):
        """``value`` (MD unit) in the TOML file's unit: the shortest decimal that reads back to ``value``."""
        if self.toml is None:
            return value
        converted = (value * self.md).value_in_unit(self.toml)
        for digits in range(12, 17):  # no float noise from the conversion, and an exact round trip
            shortest = float(f"{converted:.{digits}g}")
            if (shortest * self.toml).value_in_unit(self.md) == value:
                return shortest
        return converted

    def from_toml(self, value):
        if self.toml is None or isinstance(value, bool) or not isinstance(value, numbers.Real):
            return value
        return value * self.toml


NANOMETER = Unit(unit.nanometer, "nm", "_nm")
PICOSECOND = Unit(unit.picosecond, "ps", "_ps")
AMU = Unit(unit.amu, "amu", "_amu")
KJ_PER_MOL = Unit(unit.kilojoule_per_mole, "kJ/mol", "_kJ_per_mol")
KELVIN = Unit(unit.kelvin, "K", "_K")
PER_CUBIC_NANOMETER = Unit(unit.nanometer**-3, "nm^-3", "_per_nm3")
#: Held in radians (OpenMM's convention), written to TOML in degrees.
ANGLE = Unit(unit.radian, "rad", "_deg", unit.degree)


@dataclasses.dataclass(frozen=True)
class Spec:
    """What a field's declaration says: its description, unit, checker and TOML conversions."""

    kind: str
    doc: str
    check: typing.Callable  # (value, name) -> the stored value; raises naming ``name``
    unit: Unit = None
    optional: bool = False
    type_text: str = ""
    rule_text: str = ""
    dump: typing.Callable = None  # stored value -> TOML value
    load: typing.Callable = None  # TOML value -> constructor argument

    def key(self, name):
        return name + (self.unit.suffix if self.unit else "")

    def validate(self, name, value):
        if value is None and self.optional:
            return None
        return self.check(value, name)

    def to_toml(self, value):
        if self.dump is not None:
            return self.dump(value)
        return self.unit.to_toml(value) if self.unit else value

    def from_toml(self, value):
        if self.load is not None:
            return self.load(value)
        return self.unit.from_toml(value) if self.unit else value


def _declare(spec, default=MISSING, default_factory=MISSING):
    return dataclasses.field(default=default, default_factory=default_factory, metadata={"spec": spec})


def _bounds_text(low, high, low_open, high_open, text=""):
    suffix = f" {text}" if text else ""
    if low is not None and high is not None:
        return f"in {'(' if low_open else '['}{low:g}, {high:g}{')' if high_open else ']'}{suffix}"
    if low is not None:
        return f"{'>' if low_open else '>='} {low:g}{suffix}"
    if high is not None:
        return f"{'<' if high_open else '<='} {high:g}{suffix}"
    return ""


def _bounded(low, high, low_open, high_open, text=""):
    rule = _bounds_text(low, high, low_open, high_open, text)

    def check(value, name):
        below = low is not None and (value <= low if low_open else value < low)
        above = high is not None and (value >= high if high_open else value > high)
        if below or above:
            raise ValueError(f"{name}: must be {rule}, got {value:g}")
        return value
    return check, rule


def quantity(unit_, default=MISSING, *, low=None, high=None, low_open=False, high_open=False, optional=False,
             convert=None, rule=None, doc=""):
    """A real quantity held as a float in ``unit_``'s MD unit; accepts a Quantity or a bare number.

    ``convert(value, name)`` replaces the plain unit conversion (for ε given as a temperature, or
    a rule of its own such as the rotation angle's); ``rule`` then describes what it accepts.
    """
    check_bounds, bounds_text = _bounded(low, high, low_open, high_open, unit_.text)

    def check(value, name):
        return check_bounds(to_md(value, unit_.md, name) if convert is None else convert(value, name), name)
    return _declare(Spec("quantity", doc, check, unit_, optional, "Quantity or float", rule or bounds_text), default)


def vector(unit_, default=MISSING, *, optional=False, doc=""):
    """A point or vector of 3 finite reals held as a tuple of floats in ``unit_``'s MD unit (a list in TOML)."""
    def check(value, name):
        array = to_md_array(value, unit_.md, name)
        if array.shape != (3,):
            raise ValueError(f"{name}: expected 3 components ({unit_.text}), got shape {array.shape}")
        return tuple(float(component) for component in array)
    return _declare(Spec("vector", doc, check, unit_, optional, "sequence of 3 Quantity or float", "",
                         dump=list, load=tuple), default)


def number(default=MISSING, *, low=None, high=None, low_open=False, high_open=False, optional=False, doc=""):
    """A dimensionless real number (not a bool)."""
    check_bounds, bounds_text = _bounded(low, high, low_open, high_open)

    def check(value, name):
        if isinstance(value, bool) or not isinstance(value, numbers.Real):
            raise TypeError(f"{name}: expected a number {bounds_text}, got {type(value).__name__}")
        return check_bounds(float(value), name)
    return _declare(Spec("number", doc, check, optional=optional, type_text="float", rule_text=bounds_text), default)


def integer(default=MISSING, *, minimum=1, check=None, optional=False, doc=""):
    """An integer >= ``minimum`` (not a bool); ``check(value, name)`` replaces the plain rule."""
    checker = check or (lambda value, name: require_int(value, name, minimum=minimum))
    rule = "" if check else f">= {minimum}"
    return _declare(Spec("integer", doc, checker, optional=optional, type_text="int", rule_text=rule), default)


def flag(default=MISSING, *, doc=""):
    """True or False (a bool, nothing else)."""
    def check(value, name):
        if not isinstance(value, bool):
            raise TypeError(f"{name}: expected True or False, got {value!r}")
        return value
    return _declare(Spec("flag", doc, check, type_text="bool"), default)


def choice(allowed, default=MISSING, *, doc=""):
    """One of the strings in ``allowed``."""
    allowed = tuple(allowed)

    def check(value, name):
        if value not in allowed:
            raise ValueError(f"{name}: unknown value {value!r}; allowed: {list(allowed)}")
        return value
    return _declare(Spec("choice", doc, check, type_text="str", rule_text=f"one of {list(allowed)}"), default)


def component(check, dump, load, default_factory, *, type_text, doc=""):
    """An object (e.g. a switching function) checked by ``check``, written to TOML by ``dump`` and
    read back by ``load``."""
    return _declare(Spec("component", doc, check, type_text=type_text, dump=dump, load=load),
                    default_factory=default_factory)


def part(cls, default=None, *, doc=""):
    """A nested part of class ``cls``, or None (its TOML form is a sub-table, absent for None)."""
    def check(value, name):
        if not isinstance(value, cls):
            raise TypeError(f"{name}: expected {cls.__name__} or None, got {type(value).__name__}")
        return value
    return _declare(Spec("part", doc, check, optional=True, type_text=f"{cls.__name__} or None", dump=cls.to_dict,
                         load=lambda data: cls.from_dict(data, section=None)), default)


def _specs(cls):
    return [(item.name, item.metadata["spec"]) for item in dataclasses.fields(cls) if "spec" in item.metadata]


def _parameters_doc(cls):
    lines = ["Parameters", "----------"]
    for item in dataclasses.fields(cls):
        spec = item.metadata["spec"]
        facts = spec.rule_text or (spec.unit.text if spec.unit else "")
        if item.default is not MISSING:
            facts += ("; " if facts else "") + f"default {item.default!r}"
        elif item.default_factory is not MISSING:
            facts += ("; " if facts else "") + f"default {item.default_factory.__name__}()"
        doc = spec.doc.rstrip(".")
        lines += [f"{item.name} : {spec.type_text}" + (" or None" if spec.optional and spec.kind != "part" else ""),
                  f"    {doc}" + (f" ({facts})." if facts else ".")]
    return "\n".join(lines)


def _insert_parameters(doc, parameters):
    """``doc`` with ``parameters`` put before its Examples section (or at its end)."""
    lines = (doc or "").splitlines()
    indent = next((line[:len(line) - len(line.lstrip())] for line in lines[1:] if line.strip()), "")
    block = [indent + line for line in parameters.splitlines()] + [""]
    at = next((i for i, line in enumerate(lines) if line.strip() == "Examples"), len(lines))
    head = lines[:at]
    while head and not head[-1].strip():
        head.pop()
    return "\n".join(head + [""] + block + lines[at:]) + "\n"


@typing.dataclass_transform(frozen_default=True, field_specifiers=(dataclasses.field,))
class Part:
    """Base of the declarative parts: a subclass is made a frozen dataclass of its declared fields.

    A subclass may set ``tag = (key, value)`` (its kind in a TOML table, e.g. ``("mode", "position")``)
    and define ``_check(self)`` for the rules that tie fields together; ``_check`` may fill derived
    defaults with :meth:`_set`.
    """

    tag = None

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        dataclasses.dataclass(frozen=True, repr=False)(cls)
        cls.__doc__ = _insert_parameters(cls.__doc__, _parameters_doc(cls)) if dataclasses.fields(cls) else cls.__doc__

    def __post_init__(self):
        for name, spec in _specs(type(self)):
            self._set(name, spec.validate(name, getattr(self, name)))
        self._check()

    def _check(self):
        """Cross-field rules (none by default)."""

    def _set(self, name, value):
        object.__setattr__(self, name, value)

    def replace(self, **changes):
        """A copy with the named fields changed, validated again; unknown names raise TypeError."""
        unknown = set(changes) - {name for name, _ in _specs(type(self))}
        if unknown:
            raise TypeError(f"{type(self).__name__}.replace: unknown fields {sorted(unknown)}")
        return dataclasses.replace(self, **changes)

    def flags(self):
        """Every on/off field, nested parts included, by its TOML key path below this part
        (e.g. ``{"thermostat.buffer_cells": True}``): how a backend learns a part's options by name."""
        found = {}
        for name, spec in _specs(type(self)):
            value = getattr(self, name)
            if spec.kind == "flag":
                found[name] = value
            elif spec.kind == "part" and value is not None:
                found.update({f"{name}.{key}": nested for key, nested in value.flags().items()})
        return found

    def __repr__(self):
        def shown(value, spec):
            if value is None or spec.unit is None:
                return repr(value)
            if spec.kind == "vector":
                return "(" + ", ".join(f"{component:g}" for component in value) + f") {spec.unit.text}"
            return f"{spec.unit.to_toml(value):g} {'deg' if spec.unit.toml is not None else spec.unit.text}"
        return f"{type(self).__name__}(" + ", ".join(f"{name}={shown(getattr(self, name), spec)}"
                                                     for name, spec in _specs(type(self))) + ")"

    # TOML ---------------------------------------------------------------------------------

    def to_dict(self):
        """The part as a TOML table: keys named after the fields (with their unit), None left out."""
        data = {} if self.tag is None else {self.tag[0]: self.tag[1]}
        for name, spec in _specs(type(self)):
            value = getattr(self, name)
            if value is not None:
                data[spec.key(name)] = spec.to_toml(value)
        return data

    @classmethod
    def from_dict(cls, data, section=None):
        """The part from a TOML table; ``section`` names it in messages about missing or unknown keys."""
        where = section or cls.__name__
        data = dict(data)
        if cls.tag is not None:
            data.pop(cls.tag[0], None)
        fields = {spec.key(item.name): item for item in dataclasses.fields(cls) if (spec := item.metadata["spec"])}
        unknown = set(data) - set(fields)
        if unknown:
            raise ValueError(f"{where}: unknown keys {sorted(unknown)}; allowed: {list(fields)}")
        missing = [key for key, item in fields.items()
                   if key not in data and item.default is MISSING and item.default_factory is MISSING]
        if missing:
            raise ValueError(f"{where}: missing keys {missing}")
        arguments = {fields[key].name: fields[key].metadata["spec"].from_toml(value) for key, value in data.items()}
        for key in data:  # values held in another unit than the file's: say the rule in the file's unit
            spec = fields[key].metadata["spec"]
            if spec.unit is not None and spec.unit.toml is not None:
                try:
                    spec.validate(fields[key].name, arguments[fields[key].name])
                except ValueError:
                    rule = spec.rule_text.split(";")[0]
                    raise ValueError(f"{where}.{key}: must be {rule} ({spec.unit.toml.get_name()}s, as this "
                                     f"key's name says), got {data[key]!r}") from None
        return cls(**arguments)


def tagged_from_dict(classes, data, section, default):
    """A part from a TOML table whose tag (e.g. ``mode``) picks one of ``classes``."""
    key = classes[0].tag[0]
    kinds = {cls.tag[1]: cls for cls in classes}
    kind = dict(data).get(key, default)
    if kind not in kinds:
        raise ValueError(f"{section}.{key}: unknown {section} {key} {kind!r}; allowed: {sorted(kinds)}")
    return kinds[kind].from_dict(data, section)
