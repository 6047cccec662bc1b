"""The summary of a finished run: speed, energies, momentum drift, density and temperature profiles."""

import numpy as np
from openmm import unit


def momentum_drift(model, initial, final):
    """|P_final − P_initial| in units of the thermal momentum √(N m k_B T) (dimensionless).

    Parameters
    ----------
    model : CoupledModel
    initial, final : openmm.State
        States with velocities.
    """
    velocity = unit.nanometer / unit.picosecond
    masses = model.masses[:, None]
    initial_momentum, final_momentum = (
        np.sum(masses * state.getVelocities(asNumpy=True).value_in_unit(velocity), axis=0) for state in (initial, final))
    scene = model.scene
    thermal_momentum = np.sqrt(model.masses.sum() * scene.lennard_jones.mass * scene.kT)  # √N · m √(k_B T / m)
    return float(np.linalg.norm(final_momentum - initial_momentum) / thermal_momentum)


def profile_summary(scene, profiles):
    """The profile part of the summary: the profiles in the geometry's coordinate (``x_nm`` for a
    slab, ``r_nm`` for a sphere) and their largest relative deviations.

    Parameters
    ----------
    scene : Scene
        Gives the target number density (nm⁻³) and temperature (K).
    profiles : ProfileReporter

    Returns
    -------
    dict
        ``density_profile`` (nm⁻³), ``temperature_profile`` (K), ``mean_weight_profile``,
        ``max_density_deviation_fraction`` = max |ρ(x)/ρ₀ − 1| and
        ``max_temperature_deviation_fraction`` = max |T(x)/T − 1| over the bins; the profiles and
        deviations are None without samples.
    """
    if not profiles.n_samples:
        return {"profile_samples": 0, "density_profile": None, "temperature_profile": None,
                "max_density_deviation_fraction": None, "max_temperature_deviation_fraction": None}
    profile = profiles.profiles()
    density = profile["number_density_nm3"]
    temperature = profile["temperature_K"]
    key = f"{scene.geometry.coordinate_name}_nm"
    return {
        "profile_samples": profiles.n_samples,
        "density_profile": {key: profile[key], "number_density_nm3": density,
                            "error_nm3": profile["number_density_error"]},
        "temperature_profile": {key: profile[key], "temperature_K": temperature,
                                "error_K": profile["temperature_error"]},
        "mean_weight_profile": {key: profile[key], "mean_weight": profile["mean_weight"]},
        "max_density_deviation_fraction": float(np.nanmax(np.abs(density / scene.state.number_density - 1))),
        "max_temperature_deviation_fraction": float(np.nanmax(np.abs(temperature / scene.state.temperature - 1))),
    }


def collision_count(model, simulation):
    """MPC collisions done up to the simulation's current step (None where nothing collides).

    The reference backend's driver counts them (its collision of step k × collision_interval comes
    after that step); the native backend's collision force reports the index of its last collision
    (collision k comes at the start of the step after step k × collision_interval), so the count is
    that index, or, before the first collision of this process, the collision starts passed.
    """
    if model.collision_force is None:
        return model.driver.collision_count if model.driver is not None else None
    last = int(model.collision_force.getLastCollisionStats(simulation.context)[0])
    return last if last >= 0 else max(0, simulation.currentStep - 1) // model.scene.collision.collision_interval


def summarise(model, simulation, profiles, initial, final, wall, steps):
    """The content of a run's summary.json.

    Parameters
    ----------
    model : CoupledModel
    simulation : openmm.app.Simulation
        After the run (its step count gives the simulated time).
    profiles : ProfileReporter
    initial, final : openmm.State
        The states this process started and ended with (velocities; energies for ``final``).
    wall : float
        Wall-clock seconds of the stepping.
    steps : int
        MD steps this process ran (for the speed; a resumed run ran fewer than the total).

    Returns
    -------
    dict
        Plain values, each key naming its unit (kJ/mol, ps, s) or saying it is a count or a
        fraction, and the profiles of :func:`profile_summary`; docs/outputs.md describes each key.
    """
    scene = model.scene
    data = {
        "n_particles": model.n_particles, "steps_this_process": steps,
        "simulated_time_ps": simulation.currentStep * scene.run.time_step, "wall_seconds": wall,
        "steps_per_second": steps / wall if wall > 0 else None,
        "backend": model.backend, "platform": simulation.context.getPlatform().getName(),
        "potential_energy_kJ_per_mol": final.getPotentialEnergy().value_in_unit(unit.kilojoule_per_mole),
        "kinetic_energy_kJ_per_mol": final.getKineticEnergy().value_in_unit(unit.kilojoule_per_mole),
        "momentum_drift_thermal_momenta": momentum_drift(model, initial, final),
        "collision_count": collision_count(model, simulation),
    }
    data.update(profile_summary(scene, profiles))
    return data
