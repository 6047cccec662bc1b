"""Match MPC parameters to a measured D: the kinetic D formula fails at small mean free path.

At the matched state (λ/a ≈ 0.08) the SRD self-diffusion coefficient is dominated by collective,
hydrodynamic motion that the molecular-chaos formula of docs/theory.md §6.1 leaves out (measured +18%
there, docs/validation.md §1), while the viscosity formula holds. The calibration therefore keeps
the analytic η and corrects the D target by the measured ratio, repeating until the measured D
(finite-size corrected) meets the target:

    D_goal ← D_goal · D_target / D_measured,   parameters = match_mpc_to_targets(D_goal, η_target)

Each measurement is a pure-MPC run in a cubic box of ``cells_per_edge`` cells, streamed one step
per collision (:func:`openmm_mpc.model.collision_step_scene`), with D from the Green–Kubo sum over
collision times plus the Yeh–Hummer correction with the analytic η.
"""

import dataclasses

import numpy as np
from openmm import unit

from openmm_mpc._units import require_int
from openmm_mpc.analysis.correlation import TransverseCurrentReporter, VelocityAutocorrelationReporter
from openmm_mpc.physics.geometry import SlabGeometry
from openmm_mpc.physics.identity import ConstantIdentity
from openmm_mpc.model import build_model, collision_step_scene
from openmm_mpc.physics.collision import SRDCollision
from openmm_mpc.scene.scene import PeriodicBox
from openmm_mpc.transport.analytic import srd_transport
from openmm_mpc.transport.estimators import yeh_hummer_correction
from openmm_mpc.transport.matching import MatchingError, match_mpc_to_targets


@dataclasses.dataclass(frozen=True)
class MeasuredMPC:
    """One pure-MPC measurement: D in the periodic box, its finite-size-corrected value, ν (nm²/ps)."""

    diffusion_periodic: float
    diffusion_periodic_error: float
    diffusion: float
    kinematic_viscosity: float
    kinematic_viscosity_error: float
    box_length: float
    n_particles: int
    collisions: int


def pure_mpc_cube(scene, cells_per_edge, **run_changes):
    """``scene``'s MPC fluid alone in a cubic box of ``cells_per_edge`` cells, streamed one MD step per
    collision (:func:`openmm_mpc.model.collision_step_scene`); ``run_changes`` go to ``Scene.replace``."""
    length = scene.collision.cell_size * cells_per_edge
    pure = scene.replace(box=PeriodicBox(length, length, length), geometry=SlabGeometry(0.0, 0.0),
                         identity=ConstantIdentity(0.0), buffer_force_table=None,
                         steps=scene.collision.collision_interval, **run_changes)
    return collision_step_scene(pure)


def fluid_times(scene, cells_per_edge):
    """The times of ``scene``'s MPC fluid in a cube of ``cells_per_edge`` cells, from the SRD formulas, ps.

    Returns
    -------
    (mixing, slowest_shear)
        ``mixing``: a particle's time to diffuse one cell size, a²/(6 D), over which the lattice
        start is forgotten. ``slowest_shear``: the decay time L²/(4π² ν) of the box's slowest
        transverse mode, the longest time in the VACF of a periodic box.
    """
    collision = scene.collision
    analytic = srd_transport(collision.cell_size, collision.collision_interval * scene.run.time_step,
                             collision.rotation_angle, scene.state.number_density * collision.cell_size**3,
                             scene.lennard_jones.mass, scene.state.temperature)
    length = collision.cell_size * cells_per_edge
    return (collision.cell_size**2 / (6.0 * analytic.diffusion),
            length**2 / (4.0 * np.pi**2 * analytic.kinematic_viscosity))


def measure_pure_mpc(scene, collisions=3000, cells_per_edge=10, max_lag_ps=None, n_blocks=5, equilibration_ps=None):
    """Run ``scene``'s MPC fluid alone in a cubic box and measure D and ν.

    Parameters
    ----------
    scene : Scene
        Gives the state point, the mass and the collision rule (``scene.collision``).
    collisions : int
        Sampled collisions (after the equilibration). Default 3000.
    cells_per_edge : int
        Edge of the cubic box in cells. Default 10.
    max_lag_ps : float or None
        Upper limit of the Green–Kubo sum, ps; None (default): 3 decay times of the box's slowest
        transverse mode (:func:`fluid_times`), where its part of the VACF is down to e⁻³.
    n_blocks : int
        Blocks for the error bars. Default 5.
    equilibration_ps : float or None
        Run before sampling, ps; None (default): 5 times a particle's time to diffuse one cell
        size (:func:`fluid_times`), at least 20 collisions.
    """
    collisions = require_int(collisions, "collisions")
    cells_per_edge = require_int(cells_per_edge, "cells_per_edge", minimum=3)
    length = scene.collision.cell_size * cells_per_edge
    fast = pure_mpc_cube(scene, cells_per_edge)
    model = build_model(fast)
    simulation = model.create_simulation()
    collision_time = fast.run.time_step
    mixing, slowest_shear = fluid_times(scene, cells_per_edge)
    equilibration_ps = 5.0 * mixing if equilibration_ps is None else equilibration_ps
    simulation.step(max(20, int(np.ceil(equilibration_ps / collision_time))))
    max_lag_ps = 3.0 * slowest_shear if max_lag_ps is None else max_lag_ps
    max_lag = max(2, int(round(max_lag_ps / collision_time)))
    block = collisions // n_blocks
    vacf = VelocityAutocorrelationReporter(1, max_lag, block, n_blocks, start_step=simulation.currentStep)
    current = TransverseCurrentReporter(model.masses, length, 1, start_step=simulation.currentStep)
    simulation.reporters += [vacf, current]
    simulation.step(collisions)
    # Between collisions the velocity is constant, so the trapezoid over collision times is exact.
    diffusion = vacf.diffusion(collision_time)
    nu = current.kinematic_viscosity(collision_time, min(block - 1, 4 * max_lag), n_blocks=n_blocks)
    mass_density = model.masses.sum() / length**3
    analytic = srd_transport(scene.collision.cell_size, collision_time, scene.collision.rotation_angle,
                             fast.n_particles / cells_per_edge**3, scene.lennard_jones.mass, scene.state.temperature)
    correction = yeh_hummer_correction(scene.state.temperature, analytic.kinematic_viscosity * mass_density, length)
    return MeasuredMPC(diffusion.value, diffusion.error, diffusion.value + correction, nu.value, nu.error, length,
                       fast.n_particles, collisions)


def match_mpc_to_measured(scene, diffusion, shear_viscosity, measured_tolerance=0.03, max_iterations=5, measure=None,
                          progress=None, **matching_options):
    """MPC parameters whose *measured* D and analytic η meet the targets.

    Parameters
    ----------
    scene : Scene
        State point, mass, MD time step, box (cell sizes must divide it) and thermostat.
    diffusion : float
        Target D, nm²/ps (infinite-system value).
    shear_viscosity : Quantity or float
        Target η; a bare number is amu/(nm ps).
    measured_tolerance : float
        Accepted relative miss of the measured D. Default 0.03.
    max_iterations : int
        Measurements at most. Default 5.
    measure : callable or None
        ``measure(scene) -> MeasuredMPC``; default :func:`measure_pure_mpc` with its defaults.
    matching_options
        Passed to :func:`match_mpc_to_targets` (e.g. ``min_particles_per_cell``, ``tolerance`` of the
        analytic match); ``box_lengths``
        defaults to the scene's box (cell sizes that divide it), None frees the cell size.

    Returns
    -------
    (MatchedParameters, MeasuredMPC, list of dict): the last parameters, their measurement and the
    history of every iteration.

    Raises
    ------
    MatchingError
        When the corrected target cannot be matched, or the measured D is still outside
        ``measured_tolerance`` after ``max_iterations``.
    """
    max_iterations = require_int(max_iterations, "max_iterations")
    measure = measure or measure_pure_mpc
    state = scene.state
    goal = float(diffusion)
    history = []
    matching_options.setdefault("box_lengths", scene.box.lengths)
    for iteration in range(max_iterations):
        matched = match_mpc_to_targets(state.number_density, state.temperature, scene.lennard_jones.mass,
                                       scene.run.time_step, diffusion=goal, shear_viscosity=shear_viscosity,
                                       **matching_options)
        candidate = scene.replace(collision=SRDCollision(matched.cell_size, matched.collision_interval,
                                                         matched.rotation_angle * unit.radian,
                                                         scene.collision.thermostat))
        measured = measure(candidate)
        history.append({"iteration": iteration, "D_goal_nm2_per_ps": goal, **matched.to_json(),
                        "D_measured_nm2_per_ps": measured.diffusion,
                        "D_measured_periodic_nm2_per_ps": measured.diffusion_periodic,
                        "D_measured_error": measured.diffusion_periodic_error,
                        "nu_measured_nm2_per_ps": measured.kinematic_viscosity,
                        "nu_measured_error": measured.kinematic_viscosity_error})
        if progress:
            progress(history[-1])
        if abs(measured.diffusion / diffusion - 1) <= measured_tolerance:
            return matched, measured, history
        goal *= diffusion / measured.diffusion
    raise MatchingError(f"max_iterations: measured D still misses {diffusion} nm^2/ps by "
                        f"{measured.diffusion / diffusion - 1:+.1%} after {max_iterations} measurements "
                        f"(measured_tolerance {measured_tolerance:.0%})")

