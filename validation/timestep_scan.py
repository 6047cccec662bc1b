"""Stress: the MD time step at which the default scene becomes unstable (native backend).

For each time step (the collision time kept at 0.30 ps, so the MPC fluid is the same), runs the default scene (lattice start, no buffer force) for a fixed simulated
time with the stability guard checking every 10 steps, and records whether and when it blew up,
plus the RMS fluctuation of the total energy in a pure-LJ NVE box at the same time step (a measure
of integration error where the coupling plays no part).

    python validation/timestep_scan.py [--time 20] [--steps-list 0.005 0.01 ...]
"""

import json
import os

import numpy as np
from openmm import unit

import openmm_mpc
from openmm_mpc import SlabGeometry, SRDCollision
from openmm_mpc.run.guard import InstabilityError, StabilityGuard
from openmm_mpc.run.progress import StepProgress

from _common import parser_for, replacing, prepare_outputs


def run_until(scene, simulated_time, threads):
    model = openmm_mpc.build_model(scene)
    simulation = model.create_simulation(properties={"Threads": str(threads)})
    guard = StabilityGuard(model, interval=10)
    simulation.reporters.append(guard)
    steps = int(round(simulated_time / scene.run.time_step))
    simulation.reporters.append(StepProgress(steps, f"timestep_scan {scene.run.time_step:g} ps"))
    try:
        simulation.step(steps)
    except (InstabilityError, Exception) as error:  # OpenMM's NaN exception included
        return {"stable": False, "failed_at_step": guard.last_good_step, "message": str(error)[:300]}
    return {"stable": True}


def energy_fluctuation(scene, simulated_time, threads):
    """RMS fluctuation of the total energy per particle (kJ/mol) of a pure-LJ NVE box (NonbondedForce,
    cut but not shifted at r_c, so pairs crossing the cutoff add a floor independent of the step);
    None when that box blows up."""
    lj_scene = scene.replace(geometry=SlabGeometry(scene.box.lengths[0], 0.0))
    model = openmm_mpc.build_model(lj_scene)
    simulation = model.create_simulation(properties={"Threads": str(threads)})
    equilibration = int(round(2.0 / scene.run.time_step))
    chunk = max(1, int(round(simulated_time / 40 / scene.run.time_step)))
    simulation.reporters.append(StepProgress(equilibration + 40 * chunk, f"timestep_scan {scene.run.time_step:g} ps, LJ NVE"))
    simulation.step(equilibration)
    energies = []
    try:
        for _ in range(40):
            simulation.step(chunk)
            state = simulation.context.getState(getEnergy=True)
            energies.append((state.getPotentialEnergy() + state.getKineticEnergy()).value_in_unit(unit.kilojoule_per_mole))
    except Exception:  # OpenMM raises on NaN coordinates
        return None
    return float(np.std(energies) / scene.n_particles)


def main():
    parser = parser_for(__doc__)
    parser.add_argument("--time", type=float, default=20.0, help="simulated ps per time step")
    parser.add_argument("--time-steps", type=float, nargs="+", default=[0.005, 0.01, 0.015, 0.02, 0.03, 0.05],
                        help="MD time steps, ps; each must divide the 0.30 ps collision time")
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--out", default=os.path.join(os.path.dirname(__file__), "results", "timestep_scan.json"))
    args = parser.parse_args()
    prepare_outputs(args, args.out)
    results = []
    for dt in args.time_steps:
        base = openmm_mpc.Scene.formula_matched()
        interval = int(round(0.3 / dt))
        if abs(interval * dt - 0.3) > 1e-9:
            raise ValueError(f"time_steps: {dt} ps does not divide the 0.30 ps collision time")
        c = base.collision
        collision = SRDCollision(c.cell_size, interval, c.rotation_angle * unit.radian, c.thermostat)
        scene = base.replace(time_step=dt, backend="native", collision=collision)
        record = {"time_step_ps": dt, **run_until(scene, args.time, args.threads)}
        if record["stable"]:
            record["lj_nve_energy_rms_kJ_per_mol_particle"] = energy_fluctuation(scene, args.time, args.threads)
        print(json.dumps(record), flush=True)
        results.append(record)
    os.makedirs(os.path.dirname(args.out), exist_ok=True)
    with replacing(args.out), open(args.out, "w") as stream:
        json.dump(results, stream, indent=2)


if __name__ == "__main__":
    main()
