"""Choose MPC parameters (a, Δt_MPC, α) whose analytic, or modelled measured, D and η equal the LJ fluid's."""

import dataclasses
import math

import numpy as np
from openmm import unit
from scipy.optimize import minimize_scalar

from openmm_mpc._units import BOLTZMANN, PASCAL_SECOND_PER_MD_VISCOSITY, require_positive, to_md, viscosity_to_md
from openmm_mpc.physics.collision import whole_cells
from openmm_mpc.transport.analytic import srd_coefficient_arrays, srd_transport
from openmm_mpc.transport.diffusion_model import measured_diffusion_model

#: The seed's targets.
SEED_DIFFUSION = 0.0056  # nm²/ps
SEED_VISCOSITY_PA_S = 1.74e-4


class MatchingError(ValueError):
    """No MPC parameters reach the targets within the tolerance."""


@dataclasses.dataclass(frozen=True)
class MatchedParameters:
    """A matched MPC parameter set with what it achieves (MD units; η also in Pa s)."""

    cell_size: float
    particles_per_cell: float
    collision_interval: int
    collision_time: float
    rotation_angle: float
    diffusion: float
    shear_viscosity: float
    schmidt_number: float
    mean_free_path: float
    target_diffusion: float
    target_shear_viscosity: float
    temperature: float
    mass: float
    kinetic_diffusion: float = None
    radius_per_cell: float = None
    viscosity_ratio: float = 1.0

    @property
    def relative_error(self):
        """Largest relative deviation of D and η from their targets."""
        return max(abs(self.diffusion / self.target_diffusion - 1),
                   abs(self.shear_viscosity / self.target_shear_viscosity - 1))

    def to_json(self):
        return {"cell_size_nm": self.cell_size, "particles_per_cell": self.particles_per_cell,
                "collision_interval_steps": self.collision_interval, "collision_time_ps": self.collision_time,
                "rotation_angle_deg": float(np.degrees(self.rotation_angle)),
                "D_nm2_per_ps": self.diffusion, "eta_Pa_s": self.shear_viscosity * PASCAL_SECOND_PER_MD_VISCOSITY,
                "target_D_nm2_per_ps": self.target_diffusion,
                "target_eta_Pa_s": self.target_shear_viscosity * PASCAL_SECOND_PER_MD_VISCOSITY,
                "schmidt_number": self.schmidt_number, "mean_free_path_nm": self.mean_free_path,
                "relative_error": float(self.relative_error), "temperature_K": self.temperature, "mass_amu": self.mass,
                **({} if self.radius_per_cell is None else
                   {"D_kinetic_nm2_per_ps": self.kinetic_diffusion, "radius_per_cell": self.radius_per_cell,
                    "viscosity_over_formula": self.viscosity_ratio})}


def cell_sizes_dividing(box_lengths, smallest, largest):
    """Cell sizes a in [smallest, largest] for which every box edge is a whole number of cells."""
    sizes = []
    shortest = min(box_lengths)
    for count in range(max(1, math.floor(shortest / largest)), math.ceil(shortest / smallest) + 1):
        a = shortest / count
        if smallest <= a <= largest and all(whole_cells(length, a) is not None for length in box_lengths):
            sizes.append(a)
    return sizes


def match_mpc_to_targets(number_density, temperature, mass, time_step, diffusion=SEED_DIFFUSION,
                         shear_viscosity=SEED_VISCOSITY_PA_S * unit.pascal * unit.second, box_lengths=None,
                         min_particles_per_cell=5.0, max_particles_per_cell=20.0, tolerance=0.02,
                         max_collision_interval=1000, fluctuations=True, radius_per_cell=None, viscosity_ratio=1.0):
    """Find (a, collision interval, α) whose analytic (or modelled measured) D and η best match the targets.

    Parameters
    ----------
    number_density : Quantity or float
        n, nm⁻³.
    temperature : Quantity or float
        K.
    mass : Quantity or float
        amu.
    time_step : Quantity or float
        MD time step, ps: the collision time is a whole number of these.
    diffusion : Quantity or float
        Target D, nm²/ps (default: the seed's 0.0056).
    shear_viscosity : Quantity or float
        Target η; a bare number is amu/(nm ps) (default: the seed's 1.74e-4 Pa s).
    box_lengths : sequence of 3 Quantity/float or None
        If given, only cell sizes that divide every edge (nm) are considered; otherwise a is free.
    min_particles_per_cell, max_particles_per_cell : float
        Allowed range of M = n a³ (default 5 to 20).
    tolerance : float
        Largest accepted relative deviation of D or η (default 0.02).
    radius_per_cell : float or None
        None (default): D is the kinetic SRD formula. A number c: D is the model of the measured D,
        kinetic + k_B T/(6π (η + ρ_m D) c a) (:mod:`openmm_mpc.transport.diffusion_model`), with η the modelled one.
    viscosity_ratio : float
        The modelled η is this times the SRD formula's (default 1: the formula), e.g. a measured
        η over the formula's from a run of the fluid.

    Raises
    ------
    MatchingError
        When no parameters are within ``tolerance``, saying which constraint binds.
    """
    n = require_positive(to_md(number_density, unit.nanometer**-3, "number_density"), "number_density", " nm^-3")
    T = require_positive(to_md(temperature, unit.kelvin, "temperature"), "temperature", " K")
    m = require_positive(to_md(mass, unit.amu, "mass"), "mass", " amu")
    dt = require_positive(to_md(time_step, unit.picosecond, "time_step"), "time_step", " ps")
    D0 = require_positive(to_md(diffusion, unit.nanometer**2 / unit.picosecond, "diffusion"), "diffusion", " nm^2/ps")
    eta0 = require_positive(viscosity_to_md(shear_viscosity, "shear_viscosity"), "shear_viscosity", " amu/(nm ps)")
    if not 1.0 < min_particles_per_cell <= max_particles_per_cell:
        raise ValueError(f"min_particles_per_cell: need 1 < min <= max_particles_per_cell, got "
                         f"{min_particles_per_cell}, {max_particles_per_cell}")
    smallest, largest = (min_particles_per_cell / n) ** (1 / 3), (max_particles_per_cell / n) ** (1 / 3)
    if box_lengths is None:
        sizes = list(np.linspace(smallest, largest, 61))
    else:
        lengths = [to_md(length, unit.nanometer, "box_lengths") for length in box_lengths]
        sizes = cell_sizes_dividing(lengths, smallest, largest)
        if not sizes:
            raise MatchingError(f"box_lengths: no cell size with {min_particles_per_cell} to {max_particles_per_cell} "
                                f"particles per cell divides every box edge {lengths} nm")

    kT = BOLTZMANN * T
    viscosity_ratio = require_positive(viscosity_ratio, "viscosity_ratio")
    if radius_per_cell is not None:
        require_positive(radius_per_cell, "radius_per_cell")

    def transport(a, collision_time, alpha):
        """(D, kinetic D, η) of the model: η = ratio × formula; D kinetic, plus the collective part if c is given."""
        M = n * a**3
        nu_kin, nu_col, kinetic = srd_coefficient_arrays(a, collision_time, alpha, M, m, kT, fluctuations)
        viscosity = viscosity_ratio * M * m / a**3 * (nu_kin + nu_col)
        if radius_per_cell is None:
            return kinetic, kinetic, viscosity
        diffusion = measured_diffusion_model(a, collision_time, alpha, M, m, T, shear_viscosity=viscosity,
                                             radius_per_cell=radius_per_cell, fluctuations=fluctuations)[0]
        return diffusion, kinetic, viscosity

    def relative_error(a, collision_time, alpha):
        diffusion, _, viscosity = transport(a, collision_time, alpha)
        return np.maximum(np.abs(diffusion / D0 - 1), np.abs(viscosity / eta0 - 1))

    # Coarse search over (a, interval, α) on arrays, then a bounded refinement of α at the best.
    angles = np.radians(np.linspace(20.0, 180.0, 321))
    best = None
    for a in sizes:
        M = n * a**3
        # D grows linearly with Δt; beyond the interval where D(α = 180°) exceeds 2 D0 nothing matches.
        d_per_step = srd_coefficient_arrays(a, dt, np.pi, M, m, kT, fluctuations)[2]
        last = int(min(max_collision_interval, max(1, math.ceil(2 * D0 / d_per_step))))
        intervals = np.arange(1, last + 1)
        errors = relative_error(a, intervals[:, None] * dt, angles[None, :])
        row, column = np.unravel_index(np.argmin(errors), errors.shape)
        if best is None or errors[row, column] < best[0]:
            best = (errors[row, column], a, int(intervals[row]), angles[column])
    _, a, interval, coarse_alpha = best
    step = angles[1] - angles[0]
    refined = minimize_scalar(lambda alpha: float(relative_error(a, interval * dt, alpha)),
                              bounds=(max(coarse_alpha - step, 1e-6), min(coarse_alpha + step, np.pi)),
                              method="bounded", options={"xatol": 1e-10})
    alpha = refined.x if refined.fun < best[0] else coarse_alpha
    value = float(relative_error(a, interval * dt, alpha))
    result = srd_transport(a, interval * dt, alpha, n * a**3, m, T, fluctuations)
    diffusion, kinetic, viscosity = (float(value) for value in transport(a, interval * dt, alpha))
    matched = MatchedParameters(float(a), float(n * a**3), interval, interval * dt, float(alpha), diffusion, viscosity,
                                viscosity / (n * m * diffusion), result.mean_free_path, D0, eta0, T, m, kinetic,
                                radius_per_cell, viscosity_ratio)
    if value > tolerance:
        binding = ("max_particles_per_cell" if abs(a - largest) < 1e-9 * largest else
                   "min_particles_per_cell" if abs(a - smallest) < 1e-9 * smallest else
                   "time_step (the collision time must be a whole number of MD steps)")
        raise MatchingError(f"tolerance: best match misses the targets by {value:.1%} (> {tolerance:.1%}) with "
                            f"a = {a:.4g} nm, {interval} steps, α = {np.degrees(alpha):.4g}°; the binding constraint "
                            f"appears to be {binding}: D and η can both be met only for few particles per cell")
    return matched
