"""Measure D and η of a scene's fluid by running it: LJ alone, MPC alone, or the coupled box."""

import numpy as np
from openmm import unit

from openmm_mpc._units import PASCAL_SECOND_PER_MD_VISCOSITY, kinetic_temperature
from openmm_mpc.physics.geometry import SlabGeometry
from openmm_mpc.model import build_model
from openmm_mpc.transport.analytic import srd_transport
from openmm_mpc.transport.campaigns.stress import (SHEAR_COMPONENTS, PressureTensorSampler, shear_components,
                                                  use_native_virial)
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


def sample(model, simulation, frames, frame_interval, with_stress=False, progress=None):
    """Run and collect unwrapped positions, velocities and (optionally) shear stresses per frame.

    With ``with_stress`` (a fully atomistic model) each frame also holds the five shear components
    of the pressure tensor (:mod:`~openmm_mpc.transport.campaigns.stress`), kJ/(mol nm³).
    ``progress`` (a :class:`~openmm_mpc.run.progress.Progress` counting MD steps, or None) is
    advanced by ``frame_interval`` per frame. Returns (positions, velocities, stress or None).
    """
    n = model.scene.n_particles
    positions = np.empty((frames, n, 3))
    velocities = np.empty((frames, n, 3))
    stress = np.empty((frames, len(SHEAR_COMPONENTS))) if with_stress else None
    sampler = PressureTensorSampler(model, simulation) if with_stress else None
    for frame in range(frames):
        simulation.step(frame_interval)
        if progress is not None:
            progress.advance(frame_interval)
        if with_stress:
            positions[frame], velocities[frame], tensor = sampler.sample()
            stress[frame] = shear_components(tensor)
        else:
            state = simulation.context.getState(getPositions=True, getVelocities=True)
            positions[frame] = state.getPositions(asNumpy=True).value_in_unit(unit.nanometer)
            velocities[frame] = state.getVelocities(asNumpy=True).value_in_unit(unit.nanometer / unit.picosecond)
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
                      n_blocks=5, progress=None, forcing_collisions=4000):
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
    forcing_collisions : int
        MPC only: sampled collisions of the periodic-forcing run (in a cube of 10 cells) whose η
        enters the Yeh–Hummer correction (default 4000; see
        :func:`~openmm_mpc.transport.campaigns.shear.measure_viscosity_periodic_forcing`); 0 skips
        it, and the correction takes the transverse-current η (``yeh_hummer_eta`` says which).

    Returns
    -------
    dict in MD units (η also in Pa s) with values and errors. ``temperature_K`` is the kinetic
    temperature sampled over the frames (the Green–Kubo η and the Yeh–Hummer term use it),
    ``set_temperature_K`` the scene's. LJ: η by Green–Kubo from the five shear components of the
    pressure tensor (``stress_method`` says whose pair virial). MPC: η by the transverse current
    and by periodic forcing (``periodic_forcing``: the η used in the correction), with the analytic values.
    """
    run_scene = fluid_scene(scene, fluid)
    model = build_model(run_scene)
    with_stress = fluid == "lj" and model.fully_atomistic
    if with_stress:
        use_native_virial(model)
    simulation = model.create_simulation()
    if progress is None:
        from openmm_mpc.run.progress import Progress

        progress = Progress(max(1, equilibration // 100) * 100 + frames * frame_interval, f"transport {fluid}: step")
    equilibrate_temperature(model, simulation, equilibration, progress=progress)
    positions, velocities, stress = sample(model, simulation, frames, frame_interval, with_stress, progress)
    frame_time = frame_interval * run_scene.run.time_step
    block_frames = frames // n_blocks
    max_lag = int(round(max_lag_ps / frame_time)) if max_lag_ps else max(2, block_frames // 5)
    box = np.array(run_scene.box.lengths)
    volume = float(np.prod(box))
    mass_density = float(model.masses.sum() / volume)
    temperature = float(np.mean([kinetic_temperature(frame, model.masses) for frame in velocities]))
    result = {"fluid": fluid, "n_particles": run_scene.n_particles, "frames": frames, "frame_time_ps": frame_time,
              "integration_limit_ps": max_lag * frame_time, "n_blocks": n_blocks,
              "temperature_K": temperature, "set_temperature_K": run_scene.state.temperature}
    d_vacf = green_kubo_diffusion(velocities, frame_time, max_lag, n_blocks)
    d_msd = einstein_diffusion(positions, frame_time, max(1, max_lag // 4), max_lag, n_blocks)
    result.update({"D_vacf_nm2_per_ps": d_vacf.value, "D_vacf_error": d_vacf.error,
                   "D_msd_nm2_per_ps": d_msd.value, "D_msd_error": d_msd.error})
    if with_stress:
        eta = green_kubo_viscosity(stress, frame_time, volume, temperature, max_lag, n_blocks)
        eta_value, eta_error, method = eta.value, eta.error, "green_kubo_stress"
        result.update({"stress_method": PressureTensorSampler(model, simulation).method,
                       "stress_components": list(SHEAR_COMPONENTS)})
    else:
        nu = transverse_current_viscosity(positions, velocities, model.masses, box, frame_time, max_lag,
                                          n_blocks=n_blocks)
        eta_value, eta_error, method = nu.value * mass_density, nu.error * mass_density, "transverse_current"
    result.update({"eta_method": method, "eta_amu_per_nm_ps": eta_value, "eta_error_amu_per_nm_ps": eta_error,
                   "eta_Pa_s": eta_value * PASCAL_SECOND_PER_MD_VISCOSITY,
                   "eta_error_Pa_s": eta_error * PASCAL_SECOND_PER_MD_VISCOSITY})
    correction_eta, correction_method = eta_value, method
    if fluid == "mpc" and forcing_collisions:
        from openmm_mpc.transport.campaigns.shear import measure_viscosity_periodic_forcing

        forced = measure_viscosity_periodic_forcing(run_scene, collisions=forcing_collisions, n_blocks=n_blocks)
        correction_eta, correction_method = forced.shear_viscosity.value, "periodic_forcing"
        result["periodic_forcing"] = {**forced.to_json(),
                                      "eta_Pa_s": forced.shear_viscosity.value * PASCAL_SECOND_PER_MD_VISCOSITY,
                                      "eta_error_Pa_s": forced.shear_viscosity.error * PASCAL_SECOND_PER_MD_VISCOSITY}
    cubic = np.allclose(box, box[0])
    length = box[0] if cubic else volume ** (1 / 3)
    correction = yeh_hummer_correction(temperature, correction_eta, length) if correction_eta > 0 else 0.0
    result.update({"yeh_hummer_correction_nm2_per_ps": correction, "yeh_hummer_box": "cubic" if cubic else
                   "non-cubic: L = V^(1/3) used, an approximation",
                   "yeh_hummer_eta": correction_method,
                   "D_corrected_nm2_per_ps": d_vacf.value + correction})
    if fluid == "mpc":
        collision = run_scene.collision
        analytic = srd_transport(collision.cell_size, collision.collision_interval * run_scene.run.time_step,
                                 collision.rotation_angle, run_scene.n_particles / np.prod(run_scene.cells_per_edge),
                                 run_scene.lennard_jones.mass, run_scene.state.temperature)
        result.update({"analytic_D_nm2_per_ps": analytic.diffusion, "analytic_eta_Pa_s": analytic.shear_viscosity_pascal_second})
    return result
