"""Command line: ``python -m openmm_mpc run`` runs a scene (the built-in default unless --config)."""

import argparse
import os
import sys
import time

import numpy as np
import openmm
from openmm import app, unit

from .model import build_model
from .output import plot_profiles, write_atomically, write_json
from .reporters import ProfileReporter
from .scene import BACKENDS, PLATFORMS, Scene


def _parser():
    parser = argparse.ArgumentParser(prog="python -m openmm_mpc", description=__doc__)
    commands = parser.add_subparsers(dest="command", required=True)
    run = commands.add_parser("run", help="run a scene and write its outputs")
    run.add_argument("--config", help="scene TOML file (default: the built-in default scene)")
    run.add_argument("--steps", type=int, help="MD steps (default: the scene's run.steps)")
    run.add_argument("--out", default="runs/default", help="output directory (default: runs/default)")
    run.add_argument("--backend", choices=BACKENDS, help="force backend (default: the scene's run.backend)")
    run.add_argument("--platform", choices=PLATFORMS, help="OpenMM platform (default: the scene's run.platform)")
    run.add_argument("--seed", type=int, help="random seed (default: the scene's run.seed)")
    run.add_argument("--report-interval", type=int, help="steps between frames and profile samples")
    run.add_argument("--threads", type=int, help="CPU platform threads (default: OpenMM's choice)")
    return parser


def _scene_from_args(args):
    scene = Scene.from_toml(args.config) if args.config else Scene.default()
    changes = {key: value for key, value in (("steps", args.steps), ("seed", args.seed), ("backend", args.backend),
                                             ("platform", args.platform), ("report_interval", args.report_interval))
               if value is not None}
    return scene.replace(**changes) if changes else scene


def run(args):
    scene = _scene_from_args(args)
    os.makedirs(args.out, exist_ok=True)
    scene.to_toml(os.path.join(args.out, "scene.toml"))
    model = build_model(scene)
    properties = {"Threads": str(args.threads)} if args.threads and scene.run.platform == "CPU" else {}
    simulation = model.create_simulation(properties=properties)

    steps = scene.run.steps
    interval = scene.run.report_interval
    from mdtraj.reporters import HDF5Reporter

    trajectory_path = os.path.join(args.out, "trajectory.h5")
    if os.path.exists(trajectory_path):
        os.unlink(trajectory_path)
    trajectory = HDF5Reporter(trajectory_path, interval, velocities=True, enforcePeriodicBox=False)
    profile_start = steps // 5  # the first fifth is equilibration (the lattice melts)
    profiles = ProfileReporter(model, interval, start_step=profile_start)
    progress = app.StateDataReporter(sys.stderr, max(1, steps // 20), step=True, time=True, temperature=True,
                                     speed=True, remainingTime=True, totalSteps=steps, separator="  ")
    simulation.reporters += [trajectory, profiles, progress]
    print(f"openmm-mpc: {scene.n_particles} particles, backend {model.backend}, platform "
          f"{simulation.context.getPlatform().getName()}, {steps} steps -> {args.out}", file=sys.stderr)

    initial = simulation.context.getState(getVelocities=True)
    start = time.perf_counter()
    simulation.step(steps)
    wall = time.perf_counter() - start
    trajectory.close()

    final = simulation.context.getState(getPositions=True, getVelocities=True, getEnergy=True)
    write_atomically(os.path.join(args.out, "final_state.xml"), openmm.XmlSerializer.serialize(final))
    summary = summarise(scene, model, simulation, profiles, initial, final, wall, steps)
    summary["profile_start_step"] = profile_start
    write_json(os.path.join(args.out, "summary.json"), summary)
    if profiles.n_samples:
        plot_profiles(os.path.join(args.out, "profiles.png"), profiles.profiles(), scene)
    print(f"openmm-mpc: {summary['steps_per_second']:.1f} steps/s; max density deviation "
          f"{summary['max_density_deviation']:.3f}, max temperature deviation {summary['max_temperature_deviation']:.3f}",
          file=sys.stderr)
    return summary


def summarise(scene, model, simulation, profiles, initial, final, wall, steps):
    """The run's summary.json content."""
    masses = model.masses[:, None]
    momentum_unit = unit.nanometer / unit.picosecond
    initial_momentum = np.sum(masses * initial.getVelocities(asNumpy=True).value_in_unit(momentum_unit), axis=0)
    final_momentum = np.sum(masses * final.getVelocities(asNumpy=True).value_in_unit(momentum_unit), axis=0)
    thermal_momentum = np.sqrt(model.masses.sum() * scene.lennard_jones.mass * scene.kT)  # √N · m √(k_B T / m)
    data = {
        "n_particles": scene.n_particles, "steps": steps,
        "simulated_time_ps": steps * scene.run.time_step, "wall_seconds": wall,
        "steps_per_second": steps / wall if wall > 0 else None,
        "backend": model.backend, "platform": simulation.context.getPlatform().getName(),
        "potential_energy_kJ_per_mol": final.getPotentialEnergy().value_in_unit(unit.kilojoule_per_mole),
        "kinetic_energy_kJ_per_mol": final.getKineticEnergy().value_in_unit(unit.kilojoule_per_mole),
        "momentum_drift": float(np.linalg.norm(final_momentum - initial_momentum) / thermal_momentum),
        "collisions": model.driver.collision_count if model.driver is not None else None,
    }
    if profiles.n_samples:
        profile = profiles.profiles()
        density = profile["number_density_nm3"]
        temperature = profile["temperature_K"]
        data.update({
            "profile_samples": profiles.n_samples,
            "density_profile": {"x_nm": profile["x_nm"], "number_density_nm3": density,
                                "error_nm3": profile["number_density_error"]},
            "temperature_profile": {"x_nm": profile["x_nm"], "temperature_K": temperature,
                                    "error_K": profile["temperature_error"]},
            "mean_weight_profile": {"x_nm": profile["x_nm"], "mean_weight": profile["mean_weight"]},
            "max_density_deviation": float(np.nanmax(np.abs(density / scene.state.number_density - 1))),
            "max_temperature_deviation": float(np.nanmax(np.abs(temperature / scene.state.temperature - 1))),
        })
    else:
        data.update({"density_profile": None, "temperature_profile": None,
                     "max_density_deviation": None, "max_temperature_deviation": None})
    return data


def main(argv=None):
    args = _parser().parse_args(argv)
    try:
        if args.command == "run":
            run(args)
    except (ValueError, TypeError) as error:
        print(f"openmm-mpc: error: {error}", file=sys.stderr)
        return 2
    return 0
