"""A model of the *measured* self-diffusion coefficient of an SRD fluid: kinetic plus collective.

The kinetic (molecular-chaos) formula of docs/theory.md §6.1 leaves out the correlated motion of a
particle with the fluid around it. At small mean free path (λ/a ≲ 0.1) that collective part is a
fifth to a third of the measured D. It is modelled as the Stokes–Einstein diffusion of a sphere of
radius R = c a, with the viscosity that the tagged particle's velocity correlations decay by,
ρ_m (ν + D) = η + ρ_m D (the ν + D of the hydrodynamic long-time tail):

    D = D_kinetic(a, Δt, α, M) + k_B T / (6 π (η + ρ_m D) c a)

solved for D (a quadratic). D is the infinite-system value (finite-size corrected) and η the
fluid's measured shear viscosity. Where ν ≫ D (Schmidt number ≫ 1, the liquid-like sets that match
an LJ liquid) the collective term is k_B T/(6π η c a) to within D/ν. The radius factor c is fitted
to measured D (:func:`fit_radius_per_cell`); docs/validation.md §1d gives the fit and the sets it
is validated on.
"""

import numpy as np

from openmm_mpc._units import BOLTZMANN, require_positive
from openmm_mpc.transport.analytic import srd_coefficient_arrays

#: Starting value of the radius factor c (R = c a) before any run of the fluid corrects it: the
#: issue's estimate from the runs of docs/validation.md §1b. ``match --measured`` refits it.
DEFAULT_RADIUS_PER_CELL = 0.7


def collective_diffusion(temperature, shear_viscosity, cell_size, radius_per_cell=DEFAULT_RADIUS_PER_CELL):
    """The Stokes–Einstein term k_B T / (6 π η c a), nm²/ps (pass η + ρ_m D for the model's collective part).

    Parameters
    ----------
    temperature : float
        T, K.
    shear_viscosity : float or numpy.ndarray
        η, amu/(nm ps) (> 0).
    cell_size : float or numpy.ndarray
        a, nm (> 0).
    radius_per_cell : float
        c, the Stokes radius over the cell size (> 0); default :data:`DEFAULT_RADIUS_PER_CELL`.
    """
    require_positive(radius_per_cell, "radius_per_cell")
    return BOLTZMANN * temperature / (6.0 * np.pi * np.asarray(shear_viscosity) * radius_per_cell
                                      * np.asarray(cell_size))


def measured_diffusion_model(cell_size, collision_time, rotation_angle, particles_per_cell, mass, temperature,
                             shear_viscosity=None, radius_per_cell=DEFAULT_RADIUS_PER_CELL, fluctuations=True):
    """D = D_kinetic + k_B T / (6 π (η + ρ_m D) c a): the modelled measured (infinite-system) D, nm²/ps.

    All inputs are bare MD-unit floats or broadcasting NumPy arrays (the matcher's search grid).
    With K = k_B T/(6π c a) the equation is ρ_m D² + (η − ρ_m D_k) D − (η D_k + K) = 0, whose
    positive root is taken.

    Parameters
    ----------
    cell_size : float or numpy.ndarray
        a, nm.
    collision_time : float or numpy.ndarray
        Δt between collisions, ps.
    rotation_angle : float or numpy.ndarray
        α, radians.
    particles_per_cell : float or numpy.ndarray
        M (> 1); the mass density is ρ_m = M m / a³.
    mass : float
        amu.
    temperature : float
        K.
    shear_viscosity : float, numpy.ndarray or None
        The fluid's η, amu/(nm ps); None (default): the SRD formula's.
    radius_per_cell : float
        c; default :data:`DEFAULT_RADIUS_PER_CELL`. ``numpy.inf`` gives the kinetic formula.
    fluctuations : bool
        Poisson number-fluctuation terms in the formulas (default True).

    Returns
    -------
    (total, kinetic, collective) : tuple of float or numpy.ndarray
        nm²/ps.
    """
    kT = BOLTZMANN * temperature
    nu_kin, nu_col, kinetic = srd_coefficient_arrays(cell_size, collision_time, rotation_angle, particles_per_cell,
                                                     mass, kT, fluctuations)
    mass_density = np.asarray(particles_per_cell) * mass / np.asarray(cell_size)**3
    if shear_viscosity is None:
        shear_viscosity = mass_density * (nu_kin + nu_col)
    stokes = collective_diffusion(temperature, 1.0, cell_size, radius_per_cell)  # K = k_B T / (6π c a)
    linear = shear_viscosity - mass_density * kinetic
    total = (-linear + np.sqrt(linear**2 + 4 * mass_density * (shear_viscosity * kinetic + stokes))) / (2 * mass_density)
    return total, kinetic, total - kinetic


def fit_radius_per_cell(cell_size, kinetic_diffusion, measured_diffusion, shear_viscosity, temperature,
                        mass_density):
    """The radius factor c for which k_B T / (6 π (η + ρ_m D) c a) best fits D_measured − D_kinetic.

    Least squares in the collective part e_i = D_measured,i − D_kinetic,i over
    x_i = k_B T/(6 π (η_i + ρ_m D_measured,i) a_i): e_i ≈ x_i / c, so 1/c = Σ x_i e_i / Σ x_i².

    Parameters
    ----------
    cell_size, kinetic_diffusion, measured_diffusion, shear_viscosity : array_like
        One entry per measured parameter set: a (nm), D_kinetic and D_measured (nm²/ps, infinite
        system) and the measured η (amu/(nm ps)).
    temperature : float
        K.
    mass_density : float or array_like
        ρ_m = n m, amu/nm³.

    Raises
    ------
    ValueError
        When the measured D is not above the kinetic one on average (no collective part to fit).
    """
    measured = np.asarray(measured_diffusion, dtype=float)
    x = np.atleast_1d(collective_diffusion(temperature, np.asarray(shear_viscosity) + np.asarray(mass_density) * measured,
                                           cell_size, 1.0))
    excess = np.atleast_1d(measured - np.asarray(kinetic_diffusion, dtype=float))
    inverse = float(np.sum(x * excess) / np.sum(x * x))
    if not inverse > 0:
        raise ValueError(f"measured_diffusion: not above the kinetic D (mean excess {np.mean(excess):.3g} nm^2/ps); "
                         "no collective part to fit")
    return 1.0 / inverse
