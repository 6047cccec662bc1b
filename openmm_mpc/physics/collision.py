"""MPC collision rule (SRD with a random rotation axis) and its cell thermostat."""

import numpy as np
from openmm import unit

from openmm_mpc._units import to_md
from openmm_mpc.scene.spec import ANGLE, KELVIN, NANOMETER, Part, flag, integer, part, quantity


def rotation_angle_to_md(value, name="rotation_angle"):
    """The SRD rotation angle α in radians if it lies in (0°, 180°], else ValueError naming ``name``.

    A bare number is radians; 180° given in degrees may round just above π and is taken as π.
    """
    angle = to_md(value, unit.radian, name)
    if not 0.0 < angle <= np.pi * (1 + 1e-12):
        raise ValueError(f"{name}: must be in (0°, 180°], got {np.degrees(angle):.6g}° "
                         "(a bare number is read as radians; pass e.g. 130*unit.degree)")
    return min(angle, np.pi)


def whole_cells(length, cell_size):
    """The number of cells of edge ``cell_size`` along ``length`` (nm) if it is a whole number >= 1, else None."""
    cells = length / cell_size
    if abs(cells - round(cells)) > 1e-6 * max(1.0, cells) or round(cells) < 1:
        return None
    return int(round(cells))


class MBSThermostat(Part):
    """Cell-level Maxwell–Boltzmann scaling: after a collision, the kinetic energy of each
    cell's relative velocities is redrawn from Gamma(3(N_c − 1)/2, k_B T) (HOOMD-blue's form).

    With a collision interval of n MD steps, thermostat pass j = 1 … m happens at the step
    ⌊j n / (m + 1)⌋ after each collision step (n = 30, m = 2: steps 10 and 20), so the passes keep
    their place in time when the time step and n change together. In a pass the cells that
    ``buffer_cells`` and ``atomistic_cells`` name are rescaled, not rotated, on a fresh random grid;
    the MPC region's cells (P = 1) are untouched. The buffer makes heat between collisions, so its
    cells run hot by about half the heat made per thermostat period; more passes cut that.

    Examples
    --------
    >>> MBSThermostat(150.0, buffer_cells=True, passes_between_collisions=2).passes_between_collisions
    2
    """

    temperature: float = quantity(KELVIN, low=0.0, low_open=True, doc="Target temperature")
    buffer_cells: bool = flag(False, doc=(
        "Also thermostat, at every collision step, the cells with 0 < P < 1 (the buffer) that do not collide: "
        "their relative velocities are rescaled without a rotation, which removes the heat of force "
        "interpolation where it is made, conserving each cell's momentum"))
    atomistic_cells: bool = flag(False, doc=(
        "Also thermostat, at every collision step, the cells with P = 0 (the LJ region), the same way: a local, "
        "momentum-conserving thermostat for the atomistic particles; it perturbs the LJ dynamics"))
    passes_between_collisions: int = integer(0, minimum=0, doc=(
        "Extra thermostat passes in each collision period (0: at collisions only); needs buffer_cells or "
        "atomistic_cells, and fewer passes than the collision interval"))

    def _check(self):
        if self.passes_between_collisions and not (self.buffer_cells or self.atomistic_cells):
            raise ValueError("passes_between_collisions: the passes rescale the buffer or LJ-region cells; "
                             "set buffer_cells=True or atomistic_cells=True (or leave it 0)")


def thermostat_pass_step(step, collision_interval, passes):
    """True if ``step`` is ⌊j n / (m + 1)⌋ steps after a collision step for some j = 1 … m
    (n = ``collision_interval``, m = ``passes``), as the native force decides it."""
    offset = step % collision_interval
    if step <= 0 or offset == 0 or passes <= 0:
        return False
    j = (offset * (passes + 1) + collision_interval - 1) // collision_interval  # the only candidate: ceil
    return j <= passes and (j * collision_interval) // (passes + 1) == offset


class SRDCollision(Part):
    """Stochastic rotation dynamics with a random axis per cell.

    Every ``collision_interval`` MD steps the box is cut into cubic cells of edge ``cell_size``
    on a grid shifted by a uniform random vector in [0, a)³; in each cell holding at least two
    particles, which collides with probability P = 1 − w_cm, the velocities relative to the
    cell's centre-of-mass velocity are rotated by ``rotation_angle`` about a random axis.

    Examples
    --------
    >>> from openmm import unit
    >>> SRDCollision(0.7, 30, 126.5 * unit.degree, MBSThermostat(150.0)).collision_interval
    30
    """

    cell_size: float = quantity(NANOMETER, low=0.0, low_open=True, doc="Cell edge a")
    collision_interval: int = integer(doc="MD steps between collisions")
    rotation_angle: float = quantity(ANGLE, convert=rotation_angle_to_md, doc="Rotation angle α",
                                     rule="in (0°, 180°]; a bare number is radians, TOML holds degrees")
    thermostat: MBSThermostat = part(MBSThermostat, doc="Cell thermostat applied to colliding cells; None for none")

    def _check(self):
        if self.thermostat is not None and self.thermostat.passes_between_collisions >= self.collision_interval:
            raise ValueError(f"thermostat.passes_between_collisions: must be below the collision interval "
                             f"({self.collision_interval} steps: one pass per step at most), got "
                             f"{self.thermostat.passes_between_collisions}")

    def is_thermostat_pass(self, step):
        """Whether MD step ``step`` is one of the thermostat's passes between collisions."""
        passes = 0 if self.thermostat is None else self.thermostat.passes_between_collisions
        return bool(passes) and thermostat_pass_step(step, self.collision_interval, passes)
