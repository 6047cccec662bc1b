"""MPC collision rule (SRD with a random rotation axis) and its cell thermostat."""

import numbers

import numpy as np
from openmm import unit

from openmm_mpc._units import require_int, require_positive, to_md


def _replaced(cls, arguments, changes):
    """``cls(**arguments)`` with ``changes`` applied, refusing names the constructor does not take."""
    unknown = set(changes) - set(arguments)
    if unknown:
        raise TypeError(f"{cls.__name__}.replace: unknown arguments {sorted(unknown)}")
    return cls(**{**arguments, **changes})


class MBSThermostat:
    """Cell-level Maxwell–Boltzmann scaling: after a collision, the kinetic energy of each
    cell's relative velocities is redrawn from Gamma(3(N_c − 1)/2, k_B T) (HOOMD-blue's form).

    Parameters
    ----------
    temperature : Quantity or float
        Target temperature, K (> 0).
    buffer_cells : bool
        Also thermostat, at every collision step, the cells with 0 < P < 1 (the buffer) that do not
        collide: their relative velocities are rescaled without a rotation. Force interpolation
        makes heat in the buffer; this removes it where it is made, conserving each cell's
        momentum, and leaves the LJ region (P = 0) untouched. Default False.
    atomistic_cells : bool
        Also thermostat, at every collision step, the cells with P = 0 (the LJ region), the same
        way: relative velocities rescaled, not rotated. A local, momentum-conserving thermostat
        for the atomistic particles, for heat that the buffer cells do not catch (measured in
        docs/validation.md); it perturbs the LJ dynamics, so it is off by default.
    passes_between_collisions : int
        Extra thermostat passes in each collision period (default 0: the cells are rescaled at
        collisions only). With a collision interval of n MD steps, pass j = 1 … m happens at the
        step ⌊j n / (m + 1)⌋ after each collision step (n = 30, m = 2: steps 10 and 20), so the
        passes keep their place in time when the time step and n change together. In a pass the
        cells that ``buffer_cells`` and ``atomistic_cells`` name are rescaled, not rotated, on a
        fresh random grid; the MPC region's cells (P = 1) are untouched. The buffer makes heat
        between collisions, so its cells run hot by about half the heat made per thermostat period;
        more passes cut that. Needs ``buffer_cells`` or ``atomistic_cells``, and m < n.
    """

    def __init__(self, temperature, buffer_cells=False, atomistic_cells=False, passes_between_collisions=0):
        self.temperature = require_positive(to_md(temperature, unit.kelvin, "thermostat temperature"),
                                            "thermostat temperature", " K")
        for name, value in (("buffer_cells", buffer_cells), ("atomistic_cells", atomistic_cells)):
            if not isinstance(value, bool):
                raise TypeError(f"{name}: expected True or False, got {value!r}")
        self.buffer_cells = buffer_cells
        self.atomistic_cells = atomistic_cells
        passes = require_int(passes_between_collisions, "passes_between_collisions", minimum=0)
        if passes and not (buffer_cells or atomistic_cells):
            raise ValueError("passes_between_collisions: the passes rescale the buffer or LJ-region cells; "
                             "set buffer_cells=True or atomistic_cells=True (or leave it 0)")
        self.passes_between_collisions = passes

    def replace(self, **changes):
        """A copy with the named constructor arguments changed (validated again)."""
        return _replaced(MBSThermostat, {"temperature": self.temperature, "buffer_cells": self.buffer_cells,
                                         "atomistic_cells": self.atomistic_cells,
                                         "passes_between_collisions": self.passes_between_collisions}, changes)

    def __eq__(self, other):
        return (isinstance(other, MBSThermostat) and other.temperature == self.temperature
                and other.buffer_cells == self.buffer_cells and other.atomistic_cells == self.atomistic_cells
                and other.passes_between_collisions == self.passes_between_collisions)

    def __repr__(self):
        return (f"MBSThermostat(temperature={self.temperature} K, buffer_cells={self.buffer_cells}, "
                f"atomistic_cells={self.atomistic_cells}, passes_between_collisions={self.passes_between_collisions})")


def thermostat_pass_step(step, collision_interval, passes):
    """True if ``step`` is ⌊j n / (m + 1)⌋ steps after a collision step for some j = 1 … m
    (n = ``collision_interval``, m = ``passes``), as the native force decides it."""
    offset = step % collision_interval
    if step <= 0 or offset == 0 or passes <= 0:
        return False
    j = (offset * (passes + 1) + collision_interval - 1) // collision_interval  # the only candidate: ceil
    return j <= passes and (j * collision_interval) // (passes + 1) == offset


class SRDCollision:
    """Stochastic rotation dynamics with a random axis per cell.

    Every ``collision_interval`` MD steps the box is cut into cubic cells of edge ``cell_size``
    on a grid shifted by a uniform random vector in [0, a)³; in each cell holding at least two
    particles, which collides with probability P = 1 − w_cm, the velocities relative to the
    cell's centre-of-mass velocity are rotated by ``rotation_angle`` about a random axis.

    Parameters
    ----------
    cell_size : Quantity or float
        Cell edge a, nm (> 0).
    collision_interval : int
        MD steps between collisions, a positive integer.
    rotation_angle : Quantity or float
        α in (0°, 180°]; a bare number is radians (OpenMM's convention).
    thermostat : MBSThermostat or None
        Cell thermostat applied to colliding cells; None (default) for none.
    """

    def __init__(self, cell_size, collision_interval, rotation_angle, thermostat=None):
        self.cell_size = require_positive(to_md(cell_size, unit.nanometer, "cell_size"), "cell_size", " nm")
        self.collision_interval = require_int(collision_interval, "collision_interval", what=" number of MD steps")
        angle = to_md(rotation_angle, unit.radian, "rotation_angle")
        if not 0.0 < angle <= np.pi * (1 + 1e-12):
            raise ValueError(f"rotation_angle: must be in (0°, 180°], got {np.degrees(angle):.6g}° "
                             "(a bare number is read as radians; pass e.g. 130*unit.degree)")
        self.rotation_angle = min(angle, np.pi)  # 180° given in degrees may round just above π
        if thermostat is not None and not isinstance(thermostat, MBSThermostat):
            raise TypeError(f"thermostat: expected MBSThermostat or None, got {type(thermostat).__name__}")
        if thermostat is not None and thermostat.passes_between_collisions >= self.collision_interval:
            raise ValueError(f"thermostat.passes_between_collisions: must be below the collision interval "
                             f"({self.collision_interval} steps: one pass per step at most), got "
                             f"{thermostat.passes_between_collisions}")
        self.thermostat = thermostat

    def to_dict(self):
        data = {"cell_size_nm": self.cell_size, "collision_interval_steps": self.collision_interval,
                "rotation_angle_deg": float(np.degrees(self.rotation_angle)),
                "thermostat": self.thermostat is not None}
        if self.thermostat is not None:
            data["thermostat_temperature_K"] = self.thermostat.temperature
            data["thermostat_buffer_cells"] = self.thermostat.buffer_cells
            if self.thermostat.atomistic_cells:
                data["thermostat_atomistic_cells"] = True
            if self.thermostat.passes_between_collisions:
                data["thermostat_passes_between_collisions"] = self.thermostat.passes_between_collisions
        return data

    @classmethod
    def from_dict(cls, data, default_temperature):
        data = dict(data)
        try:
            cell_size = data.pop("cell_size_nm")
            interval = data.pop("collision_interval_steps")
            angle = data.pop("rotation_angle_deg")
        except KeyError as missing:
            raise ValueError(f"mpc: missing key {missing}") from None
        use_thermostat = data.pop("thermostat", True)
        temperature = data.pop("thermostat_temperature_K", default_temperature)
        buffer_cells = data.pop("thermostat_buffer_cells", False)
        atomistic_cells = data.pop("thermostat_atomistic_cells", False)
        passes = data.pop("thermostat_passes_between_collisions", 0)
        if data:
            raise ValueError(f"mpc: unknown keys {sorted(data)}")
        if not isinstance(use_thermostat, bool):
            raise ValueError(f"mpc.thermostat: must be true or false, got {use_thermostat!r}")
        if isinstance(angle, bool) or not isinstance(angle, numbers.Real):
            raise ValueError(f"mpc.rotation_angle_deg: must be a number of degrees, got {angle!r}")
        if passes and not use_thermostat:
            raise ValueError("mpc.thermostat_passes_between_collisions: needs thermostat = true")
        thermostat = MBSThermostat(temperature, buffer_cells, atomistic_cells, passes) if use_thermostat else None
        return cls(cell_size, interval, angle * unit.degree, thermostat)

    def replace(self, **changes):
        """A copy with the named constructor arguments changed (validated again); the rotation angle
        is radians unless given as a Quantity."""
        return _replaced(SRDCollision, {"cell_size": self.cell_size, "collision_interval": self.collision_interval,
                                        "rotation_angle": self.rotation_angle, "thermostat": self.thermostat}, changes)

    def is_thermostat_pass(self, step):
        """Whether MD step ``step`` is one of the thermostat's passes between collisions."""
        passes = 0 if self.thermostat is None else self.thermostat.passes_between_collisions
        return bool(passes) and thermostat_pass_step(step, self.collision_interval, passes)

    def __eq__(self, other):
        return isinstance(other, SRDCollision) and other.to_dict() == self.to_dict()

    def __repr__(self):
        return (f"SRDCollision(cell_size={self.cell_size} nm, collision_interval={self.collision_interval}, "
                f"rotation_angle={np.degrees(self.rotation_angle):.4g} deg, thermostat={self.thermostat!r})")
