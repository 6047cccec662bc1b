"""Match the MPC fluid by measurement: search with the model of the measured D, confirm by runs.

What a coupled flow feels is the *measured* transport of the MPC fluid, so ``match --measured``
accepts a parameter set only when its measured D (Green–Kubo + Yeh–Hummer) and its measured η
(periodic forcing) are both within the tolerance of the targets. The search itself is analytic
and cheap: η is the SRD formula times a ratio (1 to start), D is the kinetic formula plus the
collective term k_B T/(6π (η + ρ_m D) c a) (:mod:`openmm_mpc.transport.diffusion_model`). After each
confirmation run the model is corrected from all runs so far: the η ratio is the error-weighted
mean of η_measured / η_formula, and c is fitted to their measured collective parts,
D_measured − D_kinetic ≈ k_B T / (6π (η_measured + ρ_m D_measured) c a);
then the search is repeated, until both measured values meet the targets or ``max_iterations``
runs are spent; then the set closest to the targets is kept and the miss is raised.
"""

import dataclasses

import numpy as np
from openmm import unit

from openmm_mpc._units import PASCAL_SECOND_PER_MD_VISCOSITY as PA_S, require_int, require_positive
from openmm_mpc.physics.collision import SRDCollision
from openmm_mpc.scene.scene import PeriodicBox
from openmm_mpc.transport.campaigns.calibration import measure_pure_mpc
from openmm_mpc.transport.campaigns.shear import measure_viscosity_periodic_forcing
from openmm_mpc.transport.diffusion_model import DEFAULT_RADIUS_PER_CELL, fit_radius_per_cell
from openmm_mpc.transport.estimators import yeh_hummer_correction
from openmm_mpc.transport.matching import MatchingError, match_mpc_to_targets


@dataclasses.dataclass(frozen=True)
class MeasuredTransport:
    """Measured D (infinite system) and η of one MPC parameter set (nm²/ps, amu/(nm ps)); errors are 1σ."""

    diffusion: float
    diffusion_error: float
    diffusion_periodic: float
    shear_viscosity: float
    shear_viscosity_error: float
    box_length: float
    n_particles: int


class NotMatched(MatchingError):
    """The measured D or η is still outside the tolerance after the last run; ``closest`` holds the best set."""

    def __init__(self, message, closest):
        super().__init__(message)
        self.closest = closest


def candidate_scene(scene, cell_size, collision_interval, rotation_angle):
    """``scene`` with the MPC collision (a nm, steps, α rad) and its box rounded to whole cells of a."""
    lengths = [max(1, round(length / cell_size)) * cell_size for length in scene.box.lengths]
    return scene.replace(box=PeriodicBox(*lengths),
                         collision=SRDCollision(cell_size, collision_interval, rotation_angle * unit.radian,
                                                scene.collision.thermostat))


def measure_mpc_transport(scene, diffusion_collisions=6000, viscosity_collisions=6000, cells_per_edge=10):
    """Measure D and η of ``scene``'s MPC fluid alone in a cube of ``cells_per_edge`` cells.

    η by periodic forcing (:func:`~openmm_mpc.transport.campaigns.shear.measure_viscosity_periodic_forcing`),
    then D by Green–Kubo (:func:`~openmm_mpc.transport.campaigns.calibration.measure_pure_mpc`) with
    the Yeh–Hummer term of that measured η; the D error includes the η error's share of that term.

    Parameters
    ----------
    scene : Scene
        Gives the state point, mass, time step and MPC collision.
    diffusion_collisions, viscosity_collisions : int
        Sampled collisions of the two runs (default 6000 each).
    cells_per_edge : int
        Cube edge in cells (default 10).
    """
    forced = measure_viscosity_periodic_forcing(scene, collisions=viscosity_collisions, cells_per_edge=cells_per_edge)
    eta = forced.shear_viscosity
    pure = measure_pure_mpc(scene, collisions=diffusion_collisions, cells_per_edge=cells_per_edge,
                            shear_viscosity=eta.value)
    correction = yeh_hummer_correction(scene.state.temperature, eta.value, pure.box_length)
    error = float(np.hypot(pure.diffusion_periodic_error, correction * eta.error / eta.value))
    return MeasuredTransport(float(pure.diffusion), error, float(pure.diffusion_periodic), float(eta.value),
                             float(eta.error), float(pure.box_length), int(pure.n_particles))


def match_mpc_to_measured(scene, diffusion, shear_viscosity, measured_tolerance=0.03, max_iterations=3, measure=None,
                          progress=None, radius_per_cell=DEFAULT_RADIUS_PER_CELL, **matching_options):
    """MPC parameters whose *measured* D and η both meet the targets.

    Parameters
    ----------
    scene : Scene
        State point (density, temperature), mass, MD time step, box and thermostat.
    diffusion : float
        Target D, nm²/ps (infinite-system value).
    shear_viscosity : Quantity or float
        Target η; a bare number is amu/(nm ps).
    measured_tolerance : float
        Accepted relative miss of each measured value (default 0.03).
    max_iterations : int
        Confirmation runs at most (default 3).
    measure : callable or None
        ``measure(candidate_scene) -> MeasuredTransport``; default :func:`measure_mpc_transport`.
    progress : callable or None
        Called with each run's history row.
    radius_per_cell : float
        The model's starting c (default :data:`~openmm_mpc.transport.diffusion_model.DEFAULT_RADIUS_PER_CELL`).
    matching_options
        Passed to :func:`~openmm_mpc.transport.matching.match_mpc_to_targets` (``box_lengths``
        defaults to the scene's box; None frees the cell size). Its ``tolerance`` (the model's
        miss) is ignored: every search result is confirmed by a run.

    Returns
    -------
    (MatchedParameters, MeasuredTransport, list of dict)
        The accepted set (model values), its measurement and the history of every run.

    Raises
    ------
    NotMatched
        After ``max_iterations`` runs without both values within the tolerance; ``closest`` is
        (parameters, measurement, history) of the run with the smallest larger miss.
    """
    max_iterations = require_int(max_iterations, "max_iterations")
    measured_tolerance = require_positive(measured_tolerance, "measured_tolerance")
    measure = measure or measure_mpc_transport
    state, mass = scene.state, scene.lennard_jones.mass
    matching_options.setdefault("box_lengths", scene.box.lengths)
    matching_options["tolerance"] = np.inf
    ratio, history, runs, best = 1.0, [], [], None
    for iteration in range(max_iterations):
        matched = match_mpc_to_targets(state.number_density, state.temperature, mass, scene.run.time_step,
                                       diffusion=diffusion, shear_viscosity=shear_viscosity,
                                       radius_per_cell=radius_per_cell, viscosity_ratio=ratio, **matching_options)
        measured = measure(candidate_scene(scene, matched.cell_size, matched.collision_interval,
                                           matched.rotation_angle))
        d_miss = measured.diffusion / matched.target_diffusion - 1
        eta_miss = measured.shear_viscosity / matched.target_shear_viscosity - 1
        history.append({"iteration": iteration, **matched.to_json(),
                        "D_measured_nm2_per_ps": measured.diffusion, "D_measured_error": measured.diffusion_error,
                        "eta_measured_Pa_s": measured.shear_viscosity * PA_S,
                        "eta_measured_error_Pa_s": measured.shear_viscosity_error * PA_S,
                        "D_measured_miss": d_miss, "eta_measured_miss": eta_miss})
        if progress:
            progress(history[-1])
        miss = max(abs(d_miss), abs(eta_miss))
        if best is None or miss < best[0]:
            best = (miss, matched, measured)
        if miss <= measured_tolerance:
            return matched, measured, history
        # Correct the model from the runs so far: c fitted to all of them, the η ratio their
        # error-weighted mean (one run's η scatters by its error bar, 1-2%: one run alone would chase it).
        runs.append((matched, measured))
        ratios = np.array([run.shear_viscosity / (searched.shear_viscosity / searched.viscosity_ratio)
                           for searched, run in runs])
        weights = np.array([(run.shear_viscosity / run.shear_viscosity_error) ** 2 if run.shear_viscosity_error > 0
                            else 1.0 for _, run in runs])
        ratio = float(np.sum(weights * ratios) / np.sum(weights))
        try:
            radius_per_cell = fit_radius_per_cell([searched.cell_size for searched, _ in runs],
                                                  [searched.kinetic_diffusion for searched, _ in runs],
                                                  [run.diffusion for _, run in runs],
                                                  [run.shear_viscosity for _, run in runs],
                                                  state.temperature, state.number_density * mass)
        except ValueError:
            pass  # no collective part measured at these sets: keep c
    miss, matched, measured = best
    raise NotMatched(f"measured_tolerance: after {max_iterations} runs the closest set misses the targets by "
                     f"{miss:.1%} (> {measured_tolerance:.0%}): a = {matched.cell_size:.4g} nm, "
                     f"{matched.collision_interval} steps, alpha = {np.degrees(matched.rotation_angle):.4g} deg, "
                     f"measured D {measured.diffusion:.4g} nm^2/ps, eta {measured.shear_viscosity * PA_S:.4g}"
                     " Pa s", (matched, measured, history))

