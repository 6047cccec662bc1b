"""Measure D and η of a scene's fluid by running it: LJ alone, MPC alone, or the coupled box."""

import numpy as np
from openmm import unit
from scipy.spatial import cKDTree

from openmm_mpc._units import PASCAL_SECOND_PER_MD_VISCOSITY, kinetic_temperature
from openmm_mpc.physics.geometry import SlabGeometry
from openmm_mpc.model import build_model
from openmm_mpc.transport.analytic import srd_transport
from openmm_mpc.transport.estimators import (einstein_diffusion, green_kubo_diffusion, green_kubo_viscosity,
                         transverse_current_viscosity, yeh_hummer_correction)

FLUIDS = ("lj", "mpc", "coupled")


def fluid_scene(scene, fluid):
    """The scene restricted to one description: ``lj`` (w ≡ 1), ``mpc`` (w ≡ 0) or ``coupled`` (as is)."""
    if fluid not in FLUIDS:
        raise ValueError(f"fluid: unknown fluid {fluid!r}; allowed: {list(FLUIDS)}")
    if fluid == "coupled" or scene.identity.per_particle:  # w not from the geometry: nothing to restrict
        return scene
    width = scene.box.lengths[0] if fluid == "lj" else 0.0
    # w is uniform either way; a slab's own centre is kept (a sphere's is a point, not a plane).
    center = scene.geometry.center if isinstance(scene.geometry, SlabGeometry) else None
    return scene.replace(geometry=SlabGeometry(width, 0.0, center, scene.geometry.switching))


def pair_virial_off_diagonal(positions, box, lj):
    """Σ_{i<j} r_ij,α F_ij,β for (α, β) = (x, y), (x, z), (y, z), kJ/mol, for w ≡ 1 LJ (capped as the force)."""
    wrapped = np.mod(positions, box)
    pairs = cKDTree(wrapped, boxsize=box).query_pairs(lj.cutoff, output_type="ndarray")
    delta = wrapped[pairs[:, 0]] - wrapped[pairs[:, 1]]
    delta -= box * np.round(delta / box)
    r = np.linalg.norm(delta, axis=1)
    capped = np.maximum(r, lj.cap_distance)
    s6 = (lj.sigma / capped) ** 6
    magnitude = 24 * lj.epsilon * (2 * s6 * s6 - s6) / capped / r  # F_ij = magnitude · r_ij
    products = magnitude[:, None] * np.stack([delta[:, 0] * delta[:, 1], delta[:, 0] * delta[:, 2],
                                              delta[:, 1] * delta[:, 2]], axis=1)
    return products.sum(axis=0)


def sample(model, simulation, frames, frame_interval, with_stress=False, progress=None):
    """Run and collect unwrapped positions, velocities and (optionally) off-diagonal stresses per frame.

    ``progress`` (a :class:`~openmm_mpc.run.progress.Progress` counting MD steps, or None) is advanced
    by ``frame_interval`` per frame.
    """
    scene = model.scene
    box = np.array(scene.box.lengths)
    n = scene.n_particles
    positions = np.empty((frames, n, 3))
    velocities = np.empty((frames, n, 3))
    stress = np.empty((frames, 3)) if with_stress else None
    volume = float(np.prod(box))
    for frame in range(frames):
        simulation.step(frame_interval)
        if progress is not None:
            progress.advance(frame_interval)
        state = simulation.context.getState(getPositions=True, getVelocities=True)
        positions[frame] = state.getPositions(asNumpy=True).value_in_unit(unit.nanometer)
        velocities[frame] = state.getVelocities(asNumpy=True).value_in_unit(unit.nanometer / unit.picosecond)
        if with_stress:
            v = velocities[frame]
            kinetic = np.sum(model.masses[:, None] * np.stack([v[:, 0] * v[:, 1], v[:, 0] * v[:, 2], v[:, 1] * v[:, 2]], 1), 0)
            stress[frame] = (kinetic + pair_virial_off_diagonal(positions[frame], box, scene.lennard_jones)) / volume
    return positions, velocities, stress


def equilibrate_temperature(model, simulation, steps, every=100, progress=None):
    """Run ``steps`` MD steps, rescaling the velocities to the scene's T every ``every`` steps.

    A pure LJ box has no thermostat, and the lattice start is not at the liquid's energy; the
    rescaling brings it to T before the (unthermostatted) sampling starts. ``progress`` (a
    :class:`~openmm_mpc.run.progress.Progress` counting MD steps, or None) is advanced as it runs.
    """
    target = model.scene.state.temperature
    for _ in range(max(1, steps // every)):
        simulation.step(every)
        if progress is not None:
            progress.advance(every)
        velocities = simulation.context.getState(getVelocities=True).getVelocities(asNumpy=True).value_in_unit(
            unit.nanometer / unit.picosecond)
        temperature = kinetic_temperature(velocities, model.masses)
        simulation.context.setVelocities(velocities * np.sqrt(target / temperature))


def measure_transport(scene, fluid="mpc", frames=2000, frame_interval=5, equilibration=2000, max_lag_ps=None,
                      n_blocks=5, progress=None):
    """Run ``fluid`` of ``scene`` and measure D (VACF and MSD) and η with block errors.

    Parameters
    ----------
    scene : Scene
    fluid : str
        "lj", "mpc" or "coupled".
    frames, frame_interval : int
        Number of sampled frames and MD steps between them.
    equilibration : int
        MD steps run before sampling, with the temperature rescaled to T every 100 steps.
    max_lag_ps : float or None
        Upper limit of the Green–Kubo integrals, ps; default a fifth of a block.
    n_blocks : int
        Blocks of the error estimates.
    progress : Progress or None
        Counts the MD steps run; None (default): a new one, shown on a terminal.

    Returns
    -------
    dict in MD units (η also in Pa s) with values and errors; for MPC also the analytic values.
    """
    run_scene = fluid_scene(scene, fluid)
    model = build_model(run_scene)
    simulation = model.create_simulation()
    if progress is None:
        from openmm_mpc.run.progress import Progress

        progress = Progress(max(1, equilibration // 100) * 100 + frames * frame_interval, f"transport {fluid}: step")
    equilibrate_temperature(model, simulation, equilibration, progress=progress)
    with_stress = fluid == "lj"
    positions, velocities, stress = sample(model, simulation, frames, frame_interval, with_stress, progress)
    frame_time = frame_interval * run_scene.run.time_step
    block_frames = frames // n_blocks
    max_lag = int(round(max_lag_ps / frame_time)) if max_lag_ps else max(2, block_frames // 5)
    box = np.array(run_scene.box.lengths)
    volume = float(np.prod(box))
    mass_density = float(model.masses.sum() / volume)
    result = {"fluid": fluid, "n_particles": run_scene.n_particles, "frames": frames, "frame_time_ps": frame_time,
              "integration_limit_ps": max_lag * frame_time, "n_blocks": n_blocks,
              "temperature_K": run_scene.state.temperature}
    d_vacf = green_kubo_diffusion(velocities, frame_time, max_lag, n_blocks)
    d_msd = einstein_diffusion(positions, frame_time, max(1, max_lag // 4), max_lag, n_blocks)
    result.update({"D_vacf_nm2_per_ps": d_vacf.value, "D_vacf_error": d_vacf.error,
                   "D_msd_nm2_per_ps": d_msd.value, "D_msd_error": d_msd.error})
    if fluid == "lj":
        eta = green_kubo_viscosity(stress, frame_time, volume, run_scene.state.temperature, max_lag, n_blocks)
        eta_value, eta_error, method = eta.value, eta.error, "green_kubo_stress"
    else:
        nu = transverse_current_viscosity(positions, velocities, model.masses, box, frame_time, max_lag,
                                          n_blocks=n_blocks)
        eta_value, eta_error, method = nu.value * mass_density, nu.error * mass_density, "transverse_current"
    result.update({"eta_method": method, "eta_amu_per_nm_ps": eta_value, "eta_error_amu_per_nm_ps": eta_error,
                   "eta_Pa_s": eta_value * PASCAL_SECOND_PER_MD_VISCOSITY,
                   "eta_error_Pa_s": eta_error * PASCAL_SECOND_PER_MD_VISCOSITY})
    cubic = np.allclose(box, box[0])
    length = box[0] if cubic else volume ** (1 / 3)
    correction = yeh_hummer_correction(run_scene.state.temperature, eta_value, length) if eta_value > 0 else 0.0
    result.update({"yeh_hummer_correction_nm2_per_ps": correction, "yeh_hummer_box": "cubic" if cubic else
                   "non-cubic: L = V^(1/3) used, an approximation",
                   "D_corrected_nm2_per_ps": d_vacf.value + correction})
    if fluid == "mpc":
        collision = run_scene.collision
        analytic = srd_transport(collision.cell_size, collision.collision_interval * run_scene.run.time_step,
                                 collision.rotation_angle, run_scene.n_particles / np.prod(run_scene.cells_per_edge),
                                 run_scene.lennard_jones.mass, run_scene.state.temperature)
        result.update({"analytic_D_nm2_per_ps": analytic.diffusion, "analytic_eta_Pa_s": analytic.shear_viscosity_pascal_second})
    return result
