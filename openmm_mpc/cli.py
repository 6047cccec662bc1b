"""Command line of openmm-mpc.

``python -m openmm_mpc run`` runs a scene (the built-in default unless --config);
``match`` prints MPC parameters matched to the LJ fluid's D and η; ``transport`` measures them.
"""

import argparse
import json
import os
import sys
import time

import numpy as np
import openmm
from openmm import app, unit

from openmm_mpc.model import build_model
from openmm_mpc.run.output import plot_iterations, plot_profiles, write_atomically, write_json
from openmm_mpc.analysis.reporters import ProfileReporter
from openmm_mpc.run.checkpoint import CheckpointReporter, load_checkpoint
from openmm_mpc.run.guard import InstabilityError, StabilityGuard
from openmm_mpc.buffer.iteration import run_iteration, write_table
from openmm_mpc.physics.collision import SRDCollision
from openmm_mpc.scene.scene import BACKENDS, PLATFORMS, PeriodicBox, Scene
from openmm_mpc.transport.matching import SEED_DIFFUSION, SEED_VISCOSITY_PA_S, match_mpc_to_targets
from openmm_mpc.transport.campaigns.measure import FLUIDS, measure_transport
from openmm_mpc.transport.campaigns.shear import measure_viscosity_periodic_forcing
from openmm_mpc._units import PASCAL_SECOND_PER_MD_VISCOSITY


def _parser():
    parser = argparse.ArgumentParser(prog="python -m openmm_mpc", description=__doc__)
    commands = parser.add_subparsers(dest="command", required=True)
    run = commands.add_parser("run", help="run a scene and write its outputs")
    run.add_argument("--config", help="scene TOML file (default: the built-in default scene with its shipped "
                                      "buffer-force table)")
    run.add_argument("--no-buffer-force", action="store_true",
                     help="run without a buffer-force table (the default's or the config's), to see what it fixes")
    run.add_argument("--steps", type=int, help="MD steps (default: the scene's run.steps)")
    run.add_argument("--out", default="runs/default", help="output directory (default: runs/default)")
    run.add_argument("--backend", choices=BACKENDS, help="force backend (default: the scene's run.backend)")
    run.add_argument("--platform", choices=PLATFORMS, help="OpenMM platform (default: the scene's run.platform)")
    run.add_argument("--seed", type=int, help="random seed (default: the scene's run.seed)")
    run.add_argument("--report-interval", type=int, help="steps between frames and profile samples")
    run.add_argument("--threads", type=int, help="CPU platform threads (default: OpenMM's choice)")
    run.add_argument("--checkpoint-every", type=int, metavar="N", help="write a checkpoint into --out every N steps")
    run.add_argument("--resume", metavar="DIR", help="continue the run in DIR (its scene.toml and checkpoint) up to "
                                                    "--steps in total, writing the same outputs there")

    match = commands.add_parser("match", help="MPC parameters whose analytic D and eta equal the LJ fluid's")
    match.add_argument("--config", help="scene TOML giving density, temperature, mass, time step and box "
                                        "(default: the built-in default scene)")
    match.add_argument("--target-D", type=float, default=SEED_DIFFUSION, help="target D, nm^2/ps (default 0.0056)")
    match.add_argument("--target-eta", type=float, default=SEED_VISCOSITY_PA_S, help="target eta, Pa s (default 1.74e-4)")
    match.add_argument("--min-particles-per-cell", type=float, default=5.0)
    match.add_argument("--tolerance", type=float, default=0.02, help="largest relative miss of D or eta (default 0.02)")
    match.add_argument("--free-cell-size", action="store_true",
                       help="do not require the cell size to divide the scene's box (the written scene's box is "
                            "then rounded to whole cells)")
    match.add_argument("--measured", action="store_true",
                       help="match the measured D instead of the analytic one: correct the D target by pure-MPC "
                            "runs until the measured D is within --measured-tolerance (about 20 s per run)")
    match.add_argument("--measured-tolerance", type=float, default=0.03,
                       help="accepted relative miss of the measured D (default 0.03)")
    match.add_argument("--json", action="store_true", help="print one JSON object")
    match.add_argument("--write-scene", metavar="FILE.toml", help="write the scene with the matched MPC parameters")

    equilibrate = commands.add_parser("equilibrate", help="iterate the buffer force to a flat density and save it")
    equilibrate.add_argument("--config", help="scene TOML (default: the built-in default scene)")
    equilibrate.add_argument("--out", default="runs/equilibrate", help="output directory (default: runs/equilibrate)")
    equilibrate.add_argument("--iterations", type=int, default=30, help="most iterations (default 30)")
    equilibrate.add_argument("--equilibration-steps", type=int, default=500, help="steps after each update (default 500)")
    equilibrate.add_argument("--sampling-steps", type=int, default=6000, help="steps sampled per iteration (default 6000)")
    equilibrate.add_argument("--tolerance", type=float, default=0.02, help="flatness target, max |rho/rho0 - 1|")
    equilibrate.add_argument("--relaxation", type=float, default=1.0,
                             help="under-relaxation factor in (0, 1] (default 1: the ideal-gas compressibility "
                                  "already under-estimates the LJ liquid's stiffness)")
    equilibrate.add_argument("--smoothing", type=float, default=0.2,
                             help="Gaussian smoothing of the density before differentiating, nm (default 0.2)")
    equilibrate.add_argument("--edge-taper", type=float, default=0.2,
                             help="each update ramps to zero over this distance from the buffer edges, nm (default 0.2)")
    equilibrate.add_argument("--compressibility", type=float,
                             help="kappa_T of the fluid, nm^3 mol/kJ (default: the ideal gas's 1/(n kT))")
    equilibrate.add_argument("--backend", choices=BACKENDS)
    equilibrate.add_argument("--seed", type=int)

    transport = commands.add_parser("transport", help="measure D and eta of a scene's fluid by simulation")
    transport.add_argument("--config", help="scene TOML (default: the built-in default scene)")
    transport.add_argument("--fluid", choices=FLUIDS, default="mpc", help="which fluid to measure (default mpc)")
    transport.add_argument("--frames", type=int, default=3000)
    transport.add_argument("--frame-interval", type=int, default=20, help="MD steps between frames (default 20)")
    transport.add_argument("--equilibration", type=int, default=1000, help="MD steps before sampling")
    transport.add_argument("--max-lag", type=float, help="Green-Kubo integration limit, ps (default: a fifth of a block)")
    transport.add_argument("--blocks", type=int, default=5)
    transport.add_argument("--forcing-collisions", type=int, default=2000,
                           help="MPC: collisions of the periodic-forcing measurement of eta in a cubic box of 10 "
                                "cells (default 2000; 0 skips it)")
    transport.add_argument("--backend", choices=BACKENDS)
    transport.add_argument("--out", help="write the result JSON here")
    return parser


def _load_scene(args, with_buffer_force=False):
    """The scene of --config, or the built-in default (with its shipped buffer-force table if asked)."""
    if args.config:
        return Scene.from_toml(args.config)
    return Scene.default_with_buffer_force() if with_buffer_force else Scene.default()


def _scene_from_args(args):
    scene = _load_scene(args, with_buffer_force=True)
    if args.no_buffer_force:
        scene = scene.replace(buffer_force_table=None)
    changes = {key: value for key, value in (("steps", args.steps), ("seed", args.seed), ("backend", args.backend),
                                             ("platform", args.platform), ("report_interval", args.report_interval))
               if value is not None}
    return scene.replace(**changes) if changes else scene


def run(args):
    if args.resume:
        if args.config:
            raise ValueError("resume: --config cannot be combined with --resume (the run's own scene.toml is used)")
        args.config = os.path.join(args.resume, "scene.toml")
        args.out = args.resume
        if not os.path.isfile(args.config):
            raise ValueError(f"resume: {args.config} does not exist")
    scene = _scene_from_args(args)
    os.makedirs(args.out, exist_ok=True)
    scene.to_toml(os.path.join(args.out, "scene.toml"))
    model = build_model(scene)
    properties = {"Threads": str(args.threads)} if args.threads and scene.run.platform == "CPU" else {}
    simulation = model.create_simulation(properties=properties)

    steps = scene.run.steps
    interval = scene.run.report_interval
    from mdtraj.formats import HDF5TrajectoryFile
    from mdtraj.reporters import HDF5Reporter

    profile_start = steps // 5  # the first fifth is equilibration (the lattice melts)
    profiles = ProfileReporter(model, interval, start_step=profile_start)
    trajectory_path = os.path.join(args.out, "trajectory.h5")
    if args.resume:
        start_step = load_checkpoint(args.resume, model, simulation, profiles)
        _truncate_trajectory(trajectory_path, start_step, interval)
        trajectory_file = HDF5TrajectoryFile(trajectory_path, "a")
    else:
        start_step = 0
        if os.path.exists(trajectory_path):
            os.unlink(trajectory_path)
        trajectory_file = trajectory_path
    trajectory = HDF5Reporter(trajectory_file, interval, velocities=True, enforcePeriodicBox=False)
    progress = app.StateDataReporter(sys.stderr, max(1, steps // 20), step=True, time=True, temperature=True,
                                     speed=True, remainingTime=True, totalSteps=steps, separator="  ")
    guard = StabilityGuard(model, interval=min(interval, 100))
    simulation.reporters += [guard, trajectory, profiles, progress]
    if args.checkpoint_every:
        simulation.reporters.append(CheckpointReporter(args.out, model, args.checkpoint_every, profiles))
    print(f"openmm-mpc: {scene.n_particles} particles, backend {model.backend}, platform "
          f"{simulation.context.getPlatform().getName()}, steps {start_step} to {steps} -> {args.out}", file=sys.stderr)

    initial = simulation.context.getState(getVelocities=True)
    start = time.perf_counter()
    try:
        simulation.step(max(0, steps - start_step))
    except (InstabilityError, openmm.OpenMMException) as error:
        trajectory.close()
        saved = guard.write_last_good_state(os.path.join(args.out, "last_good_state.xml"))
        raise InstabilityError(f"{error}" + (f" (written to {args.out}/last_good_state.xml)" if saved else "")) from None
    wall = time.perf_counter() - start
    trajectory.close()

    final = simulation.context.getState(getPositions=True, getVelocities=True, getEnergy=True)
    write_atomically(os.path.join(args.out, "final_state.xml"), openmm.XmlSerializer.serialize(final))
    summary = summarise(scene, model, simulation, profiles, initial, final, wall, steps - start_step)
    summary.update({"steps": steps, "resumed_from_step": start_step if args.resume else None,
                    "profile_start_step": profile_start})
    write_json(os.path.join(args.out, "summary.json"), summary)
    if profiles.n_samples:
        plot_profiles(os.path.join(args.out, "profiles.png"), profiles.profiles(), scene)
    if summary["max_density_deviation"] is not None:
        print(f"openmm-mpc: {summary['steps_per_second']:.1f} steps/s; max density deviation "
              f"{summary['max_density_deviation']:.3f}, max temperature deviation "
              f"{summary['max_temperature_deviation']:.3f}", file=sys.stderr)
    return summary


def _truncate_trajectory(path, start_step, interval):
    """Drop frames written after the checkpoint we resume from (a killed run may have written some)."""
    import tables

    if not os.path.exists(path):
        return
    keep = start_step // interval
    with tables.open_file(path, "a") as handle:
        for node in handle.walk_nodes("/", classname="EArray"):
            if node.nrows > keep:
                node.truncate(keep)


def summarise(scene, model, simulation, profiles, initial, final, wall, steps):
    """The run's summary.json content (``steps``: the steps this process ran, for the speed)."""
    masses = model.masses[:, None]
    momentum_unit = unit.nanometer / unit.picosecond
    initial_momentum = np.sum(masses * initial.getVelocities(asNumpy=True).value_in_unit(momentum_unit), axis=0)
    final_momentum = np.sum(masses * final.getVelocities(asNumpy=True).value_in_unit(momentum_unit), axis=0)
    thermal_momentum = np.sqrt(model.masses.sum() * scene.lennard_jones.mass * scene.kT)  # √N · m √(k_B T / m)
    data = {
        "n_particles": scene.n_particles, "steps": steps,
        "simulated_time_ps": simulation.currentStep * scene.run.time_step, "wall_seconds": wall,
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


def match(args):
    scene = _load_scene(args)
    options = dict(box_lengths=None if args.free_cell_size else scene.box.lengths,
                   min_particles_per_cell=args.min_particles_per_cell, tolerance=args.tolerance)
    target_eta = args.target_eta * unit.pascal * unit.second
    if args.measured:
        from openmm_mpc.transport.campaigns.calibration import match_mpc_to_measured

        def progress(row):
            print(f"openmm-mpc: iteration {row['iteration']}: D goal {row['D_goal_nm2_per_ps']:.5g}, "
                  f"{row['collision_interval_steps']} steps, alpha {row['rotation_angle_deg']:.4g} deg -> measured D "
                  f"{row['D_measured_nm2_per_ps']:.5g} nm^2/ps", file=sys.stderr, flush=True)
        matched, measured, _ = match_mpc_to_measured(scene, args.target_D, target_eta,
                                                     measured_tolerance=args.measured_tolerance, progress=progress,
                                                     **options)
        data = matched.to_json()
        data.update({"D_analytic_nm2_per_ps": data["D_nm2_per_ps"], "D_nm2_per_ps": float(measured.diffusion),
                     "D_source": "measured (pure MPC, Green-Kubo + Yeh-Hummer)",
                     "D_measured_error": measured.diffusion_periodic_error})
    else:
        matched = match_mpc_to_targets(scene.state.number_density, scene.state.temperature, scene.lennard_jones.mass,
                                       scene.run.time_step, diffusion=args.target_D, shear_viscosity=target_eta,
                                       **options)
        data = matched.to_json()
    if args.json:
        print(json.dumps(data))
    else:
        for key, value in data.items():
            print(f"{key:28s} {value:.6g}" if isinstance(value, float) else f"{key:28s} {value}")
    if args.write_scene:
        a = matched.cell_size
        lengths = [max(1, round(length / a)) * a for length in scene.box.lengths]
        thermostat = scene.collision.thermostat
        matched_scene = scene.replace(
            box=PeriodicBox(*lengths),
            collision=SRDCollision(a, matched.collision_interval, matched.rotation_angle * unit.radian, thermostat))
        matched_scene.to_toml(args.write_scene)
        if lengths != list(scene.box.lengths):
            print(f"openmm-mpc: box rounded to whole cells: {lengths} nm", file=sys.stderr)
    return data


def equilibrate(args):
    scene = _load_scene(args)
    changes = {key: value for key, value in (("backend", args.backend), ("seed", args.seed)) if value is not None}
    scene = scene.replace(**changes) if changes else scene
    os.makedirs(args.out, exist_ok=True)
    model = build_model(scene)
    simulation = model.create_simulation()
    simulation.reporters.append(StabilityGuard(model, interval=100))
    progress = lambda line: print(f"openmm-mpc: {line}", file=sys.stderr)
    iteration = run_iteration(model, simulation, iterations=args.iterations, equilibration_steps=args.equilibration_steps,
                              sampling_steps=args.sampling_steps, progress=progress, relaxation=args.relaxation,
                              tolerance=args.tolerance, compressibility=args.compressibility,
                              smoothing=args.smoothing, edge_taper=args.edge_taper)
    table = os.path.join(args.out, "thermodynamic_force.csv")
    # The force measured flattest (the last one when converged): later iterations only add noise.
    best = iteration.best
    write_table(table, iteration.grid, best.force)
    scene.replace(buffer_force_table=table).to_toml(os.path.join(args.out, "scene.toml"))
    write_json(os.path.join(args.out, "iterations.json"), {
        "converged": iteration.converged, "tolerance": args.tolerance, "relaxation": args.relaxation,
        "table_from_iteration": best.iteration, "table_max_density_deviation": best.max_density_deviation,
        "compressibility_nm3_mol_per_kJ": iteration.compressibility, "prefactor": iteration.prefactor,
        "profile_x_nm": ProfileReporter(model, 1).bin_centers, "force_x_nm": iteration.grid,
        "iterations": [{"iteration": item.iteration, "max_density_deviation": item.max_density_deviation,
                        "max_density_deviation_in_buffer": item.max_density_deviation_in_buffer,
                        "density_nm3": item.density, "density_error_nm3": item.density_error,
                        "force_kJ_per_mol_nm": item.force}
                       for item in iteration.history]})
    plot_iterations(os.path.join(args.out, "thermodynamic_force.png"), iteration, model)
    print(f"openmm-mpc: {'converged' if iteration.converged else 'NOT converged'} after {len(iteration.history)} "
          f"iterations; table of iteration {best.iteration} (max |rho/rho0 - 1| = {best.max_density_deviation:.4f}) "
          f"in {table}", file=sys.stderr)
    return iteration


def transport(args):
    scene = _load_scene(args)
    if args.backend:
        scene = scene.replace(backend=args.backend)
    result = measure_transport(scene, args.fluid, frames=args.frames, frame_interval=args.frame_interval,
                               equilibration=args.equilibration, max_lag_ps=args.max_lag, n_blocks=args.blocks)
    if args.fluid == "mpc" and args.forcing_collisions:
        # The precise η of the MPC fluid (docs/validation.md §1c); the transverse current's scatters ±15%.
        forced = measure_viscosity_periodic_forcing(scene, collisions=args.forcing_collisions,
                                                    n_blocks=args.blocks).to_json()
        forced["eta_Pa_s"] = forced["eta_amu_per_nm_ps"] * PASCAL_SECOND_PER_MD_VISCOSITY
        forced["eta_error_Pa_s"] = forced["eta_error"] * PASCAL_SECOND_PER_MD_VISCOSITY
        result["periodic_forcing"] = forced
    print(json.dumps(result, indent=2))
    if args.out:
        write_json(args.out, result)
    return result


def main(argv=None):
    args = _parser().parse_args(argv)
    try:
        if args.command == "run":
            run(args)
        elif args.command == "match":
            match(args)
        elif args.command == "equilibrate":
            equilibrate(args)
        elif args.command == "transport":
            transport(args)
    except (ValueError, TypeError) as error:
        print(f"openmm-mpc: error: {error}", file=sys.stderr)
        return 2
    except InstabilityError as error:
        print(f"openmm-mpc: run stopped: {error}", file=sys.stderr)
        return 3
    return 0
