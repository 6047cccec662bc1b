"""Conversion of user input to OpenMM's MD units, with errors that name the parameter.

Every public constructor in openmm_mpc accepts an ``openmm.unit.Quantity`` or a bare number;
a bare number is read in OpenMM's MD units (nm, ps, amu, kJ/mol, K, radians).
"""

import numbers

import numpy as np
from openmm import unit

#: Boltzmann constant in kJ/(mol K), the one OpenMM uses.
BOLTZMANN = unit.MOLAR_GAS_CONSTANT_R.value_in_unit(unit.kilojoule_per_mole / unit.kelvin)

#: One OpenMM viscosity unit, amu/(nm ps), in Pa s (1 amu = 1.66053906660e-27 kg).
PASCAL_SECOND_PER_MD_VISCOSITY = 1.66053906660e-27 / (1e-9 * 1e-12)


def to_md(value, md_unit, name):
    """Return ``value`` as a float in ``md_unit``.

    Parameters
    ----------
    value : openmm.unit.Quantity or float
        A quantity compatible with ``md_unit``, or a bare number already in ``md_unit``.
    md_unit : openmm.unit.Unit
        The MD unit to convert to.
    name : str
        Parameter name used in error messages.

    Raises
    ------
    TypeError
        If ``value`` is neither a real number nor a compatible quantity.
    """
    if unit.is_quantity(value):
        if not value.unit.is_compatible(md_unit):
            raise TypeError(f"{name}: expected a quantity in units compatible with {md_unit}, got {value.unit}")
        magnitude = value.value_in_unit(md_unit)
    else:
        magnitude = value
    if isinstance(magnitude, bool) or not isinstance(magnitude, numbers.Real):
        raise TypeError(f"{name}: expected a number or an openmm.unit.Quantity, got {type(value).__name__}")
    magnitude = float(magnitude)
    if not np.isfinite(magnitude):
        raise ValueError(f"{name}: must be finite, got {magnitude}")
    return magnitude


def to_md_array(value, md_unit, name):
    """Like :func:`to_md` for array-likes; returns a float64 NumPy array."""
    if unit.is_quantity(value):
        if not value.unit.is_compatible(md_unit):
            raise TypeError(f"{name}: expected a quantity in units compatible with {md_unit}, got {value.unit}")
        value = value.value_in_unit(md_unit)
    array = np.asarray(value, dtype=float)
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name}: all values must be finite")
    return array


def energy_to_md(value, name):
    """Energy in kJ/mol; a temperature-like quantity (ε/k_B in K) is multiplied by k_B."""
    if unit.is_quantity(value) and value.unit.is_compatible(unit.kelvin):
        return to_md(value, unit.kelvin, name) * BOLTZMANN
    return to_md(value, unit.kilojoule_per_mole, name)


def kinetic_temperature(velocities, masses):
    """Σ m v² / (3 N k_B), K, for velocities (N, 3) in nm/ps and masses (N,) in amu (no constraints)."""
    return float(np.sum(masses[:, None] * velocities**2) / (3 * len(masses) * BOLTZMANN))


def require_int(value, name, minimum=1, what=""):
    """``value`` as an int if it is an integer >= ``minimum`` (not a bool), else ValueError naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < minimum:
        kind = {1: "a positive integer", 0: "a non-negative integer"}.get(minimum, f"an integer >= {minimum}")
        raise ValueError(f"{name}: must be {kind}{what}, got {value!r}")
    return int(value)


def require_positive(value, name, what=""):
    if not value > 0:
        raise ValueError(f"{name}: must be > 0{what}, got {value}")
    return value


def viscosity_to_md(value, name):
    """Shear viscosity in amu/(nm ps); a quantity in Pa s is converted (openmm.unit's amu is per mole)."""
    if unit.is_quantity(value) and value.unit.is_compatible(unit.pascal * unit.second):
        return to_md(value, unit.pascal * unit.second, name) / PASCAL_SECOND_PER_MD_VISCOSITY
    return to_md(value, unit.amu / (unit.nanometer * unit.picosecond), name)
