"""The physical parts of a scene: the LJ fluid, its state point and the periodic box."""

import numpy as np
from openmm import unit

from openmm_mpc._units import energy_to_md
from openmm_mpc.scene.spec import AMU, KELVIN, KJ_PER_MOL, NANOMETER, PER_CUBIC_NANOMETER, Part, quantity

#: r_c / σ where no cutoff is given.
DEFAULT_CUTOFF_SIGMA = 2.5
#: Cap distance / σ where none is given: U = 43 ε there, a distance the LJ liquid never reaches
#: at the state points of interest.
DEFAULT_CAP_SIGMA = 0.8


def tidy(value, digits=12):
    """``value`` rounded to ``digits`` significant digits: a derived default such as 2.5 σ without the
    noise of the product (0.85, not 0.8500000000000001), so it is written and read back as is."""
    return float(f"{value:.{digits}g}")


class LennardJones(Part):
    """Lennard-Jones fluid: U(r) = 4ε[(σ/r)¹² − (σ/r)⁶], truncated at ``cutoff``.

    One model for every force of the package and for its transport targets: the pair force is
    the LJ force for r < r_c and zero beyond, with no long-range correction. The energies differ
    by a constant per pair within r_c, which moves nothing: the weighted force reports
    w_i w_j [U(r) − U(r_c)] (shifted), a fully atomistic scene's NonbondedForce the unshifted U(r).
    Below ``cap_distance`` the weighted force holds the pair force at its value there (the
    potential continues linearly), so point-like MPC particles that overlap when they enter the
    buffer are pushed apart by a bounded force; the fully atomistic NonbondedForce is not capped,
    which changes nothing in a liquid (pairs never come within 0.8 σ, where U = 43 ε). The defaults are resolved at construction (2.5 σ and 0.8 σ) and
    stored, so :meth:`replace` of ``sigma`` keeps the cutoff and cap of the original.

    Examples
    --------
    >>> from openmm import unit
    >>> lj = LennardJones(0.34, 120 * unit.kelvin, 39.948)
    >>> lj.cutoff, lj.cap_distance
    (0.85, 0.272)
    """

    sigma: float = quantity(NANOMETER, low=0.0, low_open=True, doc="σ")
    epsilon: float = quantity(KJ_PER_MOL, low=0.0, low_open=True, convert=energy_to_md,
                              doc="ε; a quantity in K is read as ε/k_B")
    mass: float = quantity(AMU, low=0.0, low_open=True, doc="Particle mass")
    cutoff: float = quantity(NANOMETER, None, low=0.0, low_open=True, optional=True, doc="r_c; None means 2.5 σ")
    cap_distance: float = quantity(NANOMETER, None, optional=True, rule="in (0, cutoff)",
                                   doc="Distance below which the pair force is capped; None means 0.8 σ")

    def _check(self):
        if self.cutoff is None:
            self._set("cutoff", tidy(DEFAULT_CUTOFF_SIGMA * self.sigma))
        if self.cap_distance is None:
            self._set("cap_distance", tidy(DEFAULT_CAP_SIGMA * self.sigma))
        if not 0.0 < self.cap_distance < self.cutoff:
            raise ValueError(f"cap_distance: must be in (0, cutoff = {self.cutoff} nm), got {self.cap_distance} nm")

    @classmethod
    def argon(cls):
        """Argon-like LJ: σ = 0.34 nm, ε/k_B = 120 K, m = 39.948 amu, r_c = 2.5 σ."""
        return cls(0.34 * unit.nanometer, 120.0 * unit.kelvin, 39.948 * unit.amu)


class StatePoint(Part):
    """Temperature and number density shared by both descriptions of the fluid.

    Examples
    --------
    >>> StatePoint(150.0, 20.35).temperature
    150.0
    """

    temperature: float = quantity(KELVIN, low=0.0, low_open=True, doc="T")
    number_density: float = quantity(PER_CUBIC_NANOMETER, low=0.0, low_open=True, doc="n, particles per volume")


class PeriodicBox(Part):
    """Rectangular periodic box.

    Examples
    --------
    >>> PeriodicBox(11.2, 3.5, 3.5).lengths
    (11.2, 3.5, 3.5)
    """

    x: float = quantity(NANOMETER, low=0.0, low_open=True, doc="Edge length along x")
    y: float = quantity(NANOMETER, low=0.0, low_open=True, doc="Edge length along y")
    z: float = quantity(NANOMETER, low=0.0, low_open=True, doc="Edge length along z")

    @property
    def lengths(self):
        """(x, y, z), nm."""
        return (self.x, self.y, self.z)

    @property
    def volume(self):
        """x y z, nm³."""
        return float(np.prod(self.lengths))
