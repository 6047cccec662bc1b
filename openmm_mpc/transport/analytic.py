"""Analytic transport coefficients of 3D SRD with a random rotation axis (docs/theory.md §6.1).

Gompper, Ihle, Kroll, Winkler, Adv. Polym. Sci. 221 (2009), Table 1, with Poisson number
fluctuations (the e^−M terms); ``fluctuations=False`` drops them.
"""

import dataclasses

import numpy as np
from openmm import unit

from openmm_mpc._units import BOLTZMANN, PASCAL_SECOND_PER_MD_VISCOSITY, require_positive, to_md
from openmm_mpc.physics.collision import rotation_angle_to_md


@dataclasses.dataclass(frozen=True)
class SRDTransport:
    """Transport coefficients of an SRD fluid, in MD units (nm²/ps, amu/(nm ps), nm).

    Attributes
    ----------
    kinematic_viscosity_kinetic, kinematic_viscosity_collisional, kinematic_viscosity : float
        ν_kin, ν_col and ν = ν_kin + ν_col, nm²/ps.
    shear_viscosity : float
        η = ρ_m ν, amu/(nm ps) (multiply by ``PASCAL_SECOND_PER_MD_VISCOSITY`` for Pa s).
    diffusion : float
        Self-diffusion coefficient D, nm²/ps.
    schmidt_number : float
        Sc = ν / D.
    mean_free_path : float
        λ = Δt √(k_B T / m), nm.
    mass_density : float
        ρ_m = M m / a³, amu/nm³.
    """

    kinematic_viscosity_kinetic: float
    kinematic_viscosity_collisional: float
    kinematic_viscosity: float
    shear_viscosity: float
    diffusion: float
    schmidt_number: float
    mean_free_path: float
    mass_density: float

    @property
    def shear_viscosity_pascal_second(self):
        return self.shear_viscosity * PASCAL_SECOND_PER_MD_VISCOSITY

    def quantities(self):
        """The coefficients as openmm.unit Quantities."""
        area_rate = unit.nanometer**2 / unit.picosecond
        return {"kinematic_viscosity": self.kinematic_viscosity * area_rate,
                "shear_viscosity": self.shear_viscosity * unit.amu / (unit.nanometer * unit.picosecond),
                "diffusion": self.diffusion * area_rate, "schmidt_number": self.schmidt_number,
                "mean_free_path": self.mean_free_path * unit.nanometer}


def srd_transport(cell_size, collision_time, rotation_angle, particles_per_cell, mass, temperature,
                  fluctuations=True):
    """ν_kin, ν_col, η, D, Sc and λ of 3D SRD with a random rotation axis.

    Parameters
    ----------
    cell_size : Quantity or float
        a, nm.
    collision_time : Quantity or float
        Δt between collisions, ps.
    rotation_angle : Quantity or float
        α in (0°, 180°]; a bare number is radians.
    particles_per_cell : float
        Mean number M of particles per cell (> 1).
    mass : Quantity or float
        Particle mass, amu.
    temperature : Quantity or float
        K.
    fluctuations : bool
        Include the Poisson number-fluctuation terms (default True).
    """
    a = require_positive(to_md(cell_size, unit.nanometer, "cell_size"), "cell_size", " nm")
    dt = require_positive(to_md(collision_time, unit.picosecond, "collision_time"), "collision_time", " ps")
    alpha = rotation_angle_to_md(rotation_angle)
    m = require_positive(to_md(mass, unit.amu, "mass"), "mass", " amu")
    kT = BOLTZMANN * require_positive(to_md(temperature, unit.kelvin, "temperature"), "temperature", " K")
    M = float(particles_per_cell)
    if not M > 1.0:
        raise ValueError(f"particles_per_cell: must be > 1 (a cell of one particle cannot collide), got {M}")
    nu_kin, nu_col, diffusion = srd_coefficient_arrays(a, dt, alpha, M, m, kT, fluctuations)
    rho_m = M * m / a**3
    nu = nu_kin + nu_col
    return SRDTransport(*(float(value) for value in (nu_kin, nu_col, nu, rho_m * nu, diffusion, nu / diffusion,
                                                      dt * np.sqrt(kT / m), rho_m)))


def srd_coefficient_arrays(a, dt, alpha, M, m, kT, fluctuations=True):
    """ν_kin, ν_col, D in MD units for (broadcasting) NumPy arrays of bare MD-unit inputs; no checks."""
    effective = M - 1.0 + np.exp(-M) if fluctuations else M - 1.0
    cos_a, cos_2a = np.cos(alpha), np.cos(2 * alpha)
    nu_kin = kT * dt / (2 * m) * (5 * M / (effective * (2 - cos_a - cos_2a)) - 1)
    nu_col = a * a / (18 * dt) * (1 - cos_a) * effective / M
    diffusion = kT * dt / (2 * m) * (3 * M / (effective * (1 - cos_a)) - 1)
    return nu_kin, nu_col, diffusion
