"""Pure-MPC runs that measure D: the kinetic D formula fails at small mean free path.

At the matched state (λ/a ≈ 0.08) the SRD self-diffusion coefficient is dominated by collective,
hydrodynamic motion that the molecular-chaos formula of docs/theory.md §6.1 leaves out (measured +18%
there, docs/validation.md §1), while the viscosity formula holds to a few per cent. The model of the
measured D is :mod:`openmm_mpc.transport.diffusion_model`; matching to measured D and η is
:func:`openmm_mpc.transport.campaigns.confirm.match_mpc_to_measured`.

Each measurement is a pure-MPC run in a cubic box of ``cells_per_edge`` cells, streamed one step
per collision (:func:`openmm_mpc.model.collision_step_scene`), with D from the Green–Kubo sum over
collision times plus the Yeh–Hummer correction (with the analytic η, or a measured one if given).
"""

import dataclasses

import numpy as np

from openmm_mpc._units import require_int
from openmm_mpc.analysis.correlation import TransverseCurrentReporter, VelocityAutocorrelationReporter
from openmm_mpc.physics.geometry import SlabGeometry
from openmm_mpc.physics.identity import ConstantIdentity
from openmm_mpc.model import build_model, collision_step_scene
from openmm_mpc.scene.scene import PeriodicBox
from openmm_mpc.transport.analytic import srd_transport
from openmm_mpc.transport.estimators import yeh_hummer_correction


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


def measure_pure_mpc(scene, collisions=3000, cells_per_edge=10, max_lag_ps=None, n_blocks=5, equilibration_ps=None,
                     shear_viscosity=None):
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
    shear_viscosity : float or None
        η of the Yeh–Hummer term, amu/(nm ps); None (default): the SRD formula's (pass the
        periodic-forcing η where it is measured).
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
    eta = analytic.kinematic_viscosity * mass_density if shear_viscosity is None else shear_viscosity
    correction = yeh_hummer_correction(scene.state.temperature, eta, length)
    return MeasuredMPC(diffusion.value, diffusion.error, diffusion.value + correction, nu.value, nu.error, length,
                       fast.n_particles, collisions)
