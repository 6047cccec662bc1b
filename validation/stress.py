"""Stress suite (issue 6): long runs, bad starts, strong flow, extreme buffers, on the native backend.

Every case runs with the package's StabilityGuard (non-finite values, > 15 thermal speeds, T
outside 0.5–2 T0) and records what happened. Cases:

- ``long``: the default scene with its shipped buffer-force table
  (``Scene.default_with_buffer_force()``, what ``openmm-mpc run`` runs) for ``--long-steps`` MD
  steps (default 10^6 = 10 ns) after 20,000 steps of equilibration, in windows of ``--window``
  steps. Per window: the kinetic temperature of the whole box, the mean density of the LJ slab
  and of the MPC region, and the density profile in σ/2 bins. Pass when the box T and both region
  densities stay within 2% of their targets in every window, and the profile shows no drift: for
  every bin, |last window − first window| ≤ 4 √2 s, with s the bin's standard deviation over all
  windows (each window is 500 ps, far longer than any correlation time of the density, so windows
  are independent samples; the per-sample errors of one window are not, which is why they are not
  used here).
- ``overlapping_start``: positions uniformly random in the box (particles overlap; the capped
  core bounds the forces) instead of the lattice. Recorded: what the guard says without
  minimisation; then a new random start minimised with OpenMM's ``minimizeEnergy`` (200
  iterations); pass when that run never trips the guard and T is within 5% of T0 after 20 ps.
- ``strong_flow``: every particle gets +U along x (U = 0.1, 0.2, 0.3 and 0.5 nm/ps: 0.57 to 2.8
  thermal speeds, Mach 0.44 to 2.2 against the MPC gas's sound speed), so the fluid
  streams through the buffers into the LJ slab. Two scenes: the default with its shipped
  buffer-force table (what ``openmm-mpc run`` runs) and without it. The model's momentum remover is
  dropped to let the flow exist; pass when the guard never fires for ``--flow-steps`` (default
  5,000) and, without the table, the total momentum is conserved to 1e-6 relative (the table is
  an external field: with it the change of the flow is recorded, not judged). The mean flow, the
  temperature of the motion relative to the flow and the densest 0.7 nm slice along x are recorded
  every 2 ps: force interpolation is not energy conserving, every particle now crosses a buffer
  once per L_x / U (22 ps at 0.5 nm/ps), and the flow can pile particles up in front of the slab.
- ``thin_buffer`` (0.2 nm) and ``wide_buffer`` (2.8 nm): 20 ps each; pass when the guard never
  fires and T ends within 5% of T0.

    python validation/stress.py [--cases ...] [--long-steps 1000000]   (about 15 minutes on 2 quiet cores)
"""

import json
import os
import sys
import time

import numpy as np
from openmm import unit

import openmm_mpc
from openmm_mpc import ProfileReporter, SlabGeometry
from openmm_mpc._units import BOLTZMANN, kinetic_temperature
from openmm_mpc.run.guard import InstabilityError, StabilityGuard
from openmm_mpc.run.progress import StepProgress

from _common import parser_for, replacing, prepare_outputs

# Largest |Δρ|/(√2 s) over the ~66 σ/2 bins between the first and last window: for independent
# Gaussian bins the chance that any exceeds 4 is 66 · 6e-5 ≈ 0.4% (s estimated from 20 windows
# makes the tail a little heavier: Student t with 19 degrees of freedom, about 5% in all).
DRIFT_Z_LIMIT = 4.0
CASES = ("long", "overlapping_start", "strong_flow", "thin_buffer", "wide_buffer")


def state_arrays(simulation):
    state = simulation.context.getState(getPositions=True, getVelocities=True)
    return (state.getPositions(asNumpy=True).value_in_unit(unit.nanometer),
            state.getVelocities(asNumpy=True).value_in_unit(unit.nanometer / unit.picosecond))


def guarded(model, simulation, steps, chunk=1000):
    """Run ``steps`` with a guard; returns (None, wall) or (error message, wall)."""
    guard = StabilityGuard(model, interval=100)
    simulation.reporters.append(guard)
    start = time.perf_counter()
    try:
        done = 0
        while done < steps:
            simulation.step(min(chunk, steps - done))
            done += min(chunk, steps - done)
    except InstabilityError as error:
        return str(error), time.perf_counter() - start
    finally:
        simulation.reporters.remove(guard)
    return None, time.perf_counter() - start


def long_run(steps, window, progress):
    scene = openmm_mpc.Scene.default_with_buffer_force()
    model = openmm_mpc.build_model(scene)
    simulation = model.create_simulation()
    simulation.reporters.append(StepProgress(20_000 + max(1, steps // window) * window, "stress long"))
    simulation.step(20_000)  # the density profile relaxes from the lattice start over ~10^4 steps
    temperature, density = scene.state.temperature, scene.state.number_density
    windows, densities, failure = [], [], None
    wall = 0.0
    for _ in range(max(1, steps // window)):
        profile = ProfileReporter(model, 100)
        simulation.reporters.append(profile)
        failure, seconds = guarded(model, simulation, window)
        wall += seconds
        simulation.reporters.remove(profile)
        if failure:
            break
        profiles = profile.profiles()
        counts = profile_counts(profile)
        centres = 0.5 * (profile.edges[1:] + profile.edges[:-1])
        weight = scene.geometry.switching_weight(scene.geometry.points_at(centres), scene.box.lengths)
        box_t = float(np.sum(profiles["temperature_K"] * counts) / np.sum(counts))
        row = {"end_step": simulation.currentStep, "box_T_K": box_t,
               "lj_slab_density_nm3": float(np.mean(profiles["number_density_nm3"][weight == 1.0])),
               "mpc_region_density_nm3": float(np.mean(profiles["number_density_nm3"][weight == 0.0])),
               "max_abs_density_deviation": float(np.max(np.abs(profiles["number_density_nm3"] / density - 1))),
               "max_abs_temperature_deviation": float(np.max(np.abs(profiles["temperature_K"] / temperature - 1)))}
        windows.append(row)
        densities.append(profiles["number_density_nm3"])
        progress(f"long: step {simulation.currentStep}, box T {box_t:.1f} K, LJ slab density "
                 f"{row['lj_slab_density_nm3'] / density - 1:+.3f}, max |rho/rho0 - 1| "
                 f"{row['max_abs_density_deviation']:.3f}, {wall:.0f} s")
    densities = np.array(densities)
    drift_z = None
    if len(densities) >= 3:
        spread = densities.std(axis=0, ddof=1)
        drift_z = float(np.max(np.abs(densities[-1] - densities[0]) / (np.sqrt(2.0) * spread)))

    def worst(key, target):
        values = np.array([row[key] for row in windows])
        return float(np.max(np.abs(values / target - 1))) if values.size else None

    deviations = {"max_abs_box_T_deviation": worst("box_T_K", temperature),
                  "max_abs_lj_slab_density_deviation": worst("lj_slab_density_nm3", density),
                  "max_abs_mpc_region_density_deviation": worst("mpc_region_density_nm3", density)}
    passed = (failure is None and bool(windows) and all(value <= 0.02 for value in deviations.values())
              and (drift_z is None or drift_z <= DRIFT_Z_LIMIT))
    mean_profile = densities.mean(axis=0) if len(densities) else None
    return {"case": "long", "scene": "Scene.default_with_buffer_force()", "steps": int(simulation.currentStep),
            "wall_seconds": wall, "failure": failure, "windows": windows, **deviations,
            "density_drift_max_z": drift_z,
            "all_windows_max_abs_density_deviation": float(np.max(np.abs(mean_profile / density - 1)))
            if mean_profile is not None else None,
            "window_density_profiles_nm3": densities.round(5).tolist(), "passed": bool(passed)}


def profile_counts(profile):
    return np.array(profile.counts, dtype=float).sum(0)


def short_case(name, steps=2000, flow_speed=0.5, with_table=False):
    scene = openmm_mpc.Scene.default_with_buffer_force() if with_table else openmm_mpc.Scene.default()
    if name == "thin_buffer":
        scene = scene.replace(geometry=SlabGeometry(2.1, 0.2))
    elif name == "wide_buffer":
        scene = scene.replace(geometry=SlabGeometry(2.1, 2.8))
    model = openmm_mpc.build_model(scene)
    if name == "strong_flow":
        model.system.removeForce(next(i for i, force in enumerate(model.system.getForces())
                                      if force is model.momentum_remover or force.getName() == "CMMotionRemover"))
    simulation = model.create_simulation()
    total = steps // 200 * 200 if name == "strong_flow" else steps + (200 if name == "overlapping_start" else 0)
    simulation.reporters.append(StepProgress(total, f"stress {name}"))
    temperature = scene.state.temperature
    result = {"case": name, "steps": steps, "n_particles": scene.n_particles, "buffer_force_table": with_table}
    if name == "overlapping_start":
        rng = np.random.default_rng(11)
        simulation.context.setPositions(rng.uniform(0, 1, (scene.n_particles, 3)) * np.array(scene.box.lengths))
        failure, _ = guarded(model, simulation, 200)
        result["without_minimization"] = failure or "stable"
        # What a user does with a bad start: OpenMM's minimiser, then the run.
        simulation.context.setPositions(rng.uniform(0, 1, (scene.n_particles, 3)) * np.array(scene.box.lengths))
        simulation.context.setVelocities(model.velocities)
        simulation.minimizeEnergy(maxIterations=200)
    if name == "strong_flow":
        _, velocities = state_arrays(simulation)
        velocities[:, 0] += flow_speed
        result["flow_speed_nm_per_ps"] = flow_speed
        thermal_speed = float(np.sqrt(BOLTZMANN * temperature / scene.lennard_jones.mass))
        # Against the thermal speed, and the MPC ideal gas's adiabatic sound speed √(5 k_B T / 3 m).
        result["flow_over_thermal_speed"] = flow_speed / thermal_speed
        result["flow_mach_number_mpc"] = flow_speed / (thermal_speed * np.sqrt(5.0 / 3.0))
        simulation.context.setVelocities(velocities)
        momentum_start = np.sum(model.masses[:, None] * velocities, axis=0)
    if name == "strong_flow":  # the temperature of the motion relative to the flow, every 2 ps
        series, piles, flows, failure, wall = [], [], [], None, 0.0
        box_x = scene.box.lengths[0]
        for _ in range(steps // 200):
            failure, seconds = guarded(model, simulation, 200)
            wall += seconds
            if failure:
                break
            positions, velocities = state_arrays(simulation)
            series.append(kinetic_temperature(velocities - velocities.mean(0), model.masses))
            flows.append(float(velocities[:, 0].mean()))
            # The densest 0.7 nm slice along x, over ρ0: where the flow piles particles up.
            counts = np.bincount((np.mod(positions[:, 0], box_x) / box_x * 16).astype(int) % 16, minlength=16)
            piles.append(counts.max() / (scene.n_particles / 16))
        result["relative_T_K_every_2ps"] = [round(value, 1) for value in series]
        result["max_slice_density_over_mean_every_2ps"] = [round(value, 2) for value in piles]
        result["flow_velocity_x_every_2ps"] = [round(value, 4) for value in flows]
    else:
        failure, wall = guarded(model, simulation, steps)
    positions, velocities = state_arrays(simulation)
    result.update({"failure": failure, "wall_seconds": wall})
    if failure is None:
        if name == "strong_flow":
            momentum = np.sum(model.masses[:, None] * velocities, axis=0)
            drift = float(np.linalg.norm(momentum - momentum_start) / np.linalg.norm(momentum_start))
            flow = momentum / model.masses.sum()
            relative_t = kinetic_temperature(velocities - flow, model.masses)
            result.update({"momentum_relative_change": drift, "flow_velocity_nm_per_ps": flow.tolist(),
                           "relative_T_K": relative_t,
                           # With the table (an external field) momentum is not conserved: recorded only.
                           "passed": with_table or drift <= 1e-6})
        else:
            final_t = kinetic_temperature(velocities, model.masses)
            result.update({"final_T_K": final_t, "passed": abs(final_t / temperature - 1) <= 0.05})
    else:
        result["passed"] = False
    return result


def main():
    parser = parser_for(__doc__)
    parser.add_argument("--cases", nargs="+", default=list(CASES), choices=CASES)
    parser.add_argument("--long-steps", type=int, default=1_000_000)
    parser.add_argument("--window", type=int, default=50_000)
    parser.add_argument("--flow-steps", type=int, default=5_000)
    parser.add_argument("--flow-speeds", type=float, nargs="+", default=[0.1, 0.2, 0.3, 0.5], help="nm/ps")
    parser.add_argument("--out", default=os.path.join(os.path.dirname(__file__), "results", "stress.json"))
    args = parser.parse_args()
    prepare_outputs(args, args.out)

    def progress(message):
        print(message, file=sys.stderr, flush=True)

    results = []
    for case in args.cases:
        if case == "long":
            results.append(long_run(args.long_steps, min(args.window, args.long_steps), progress))
        elif case == "strong_flow":
            for with_table in (True, False):
                for speed in args.flow_speeds:
                    results.append(short_case(case, args.flow_steps, speed, with_table))
                    progress(json.dumps({key: value for key, value in results[-1].items()}))
        else:
            results.append(short_case(case))
        progress(json.dumps({key: value for key, value in results[-1].items()
                             if key not in ("windows", "window_density_profiles_nm3")}))
    with replacing(args.out), open(args.out, "w") as stream:
        json.dump(results, stream, indent=2)


if __name__ == "__main__":
    main()
