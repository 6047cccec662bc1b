"""Why the random walk in w runs hot (issue 5): the heating rate between two thermostat events.

Pure-identity cubic boxes (4.2 nm, 1,508 particles; no slab) of the default fluid, with every
particle's w either constant (0.5) or random-walking (reflecting Gaussian steps of ``step_size``
every 10 MD steps). All cells collide or are rescaled by the MBS thermostat every 30 steps (0.3 ps),
so the kinetic temperature right after a collision is T0; between collisions nothing removes heat.
The script records T at every MD step over ``--intervals`` collision intervals and fits the mean
rise per ps.

A jump of w changes the pair energies w_i w_j U_ij of a configuration that had relaxed under the
old weights (force interpolation has no potential that the jump would conserve); the excess relaxes
into heat. If each jump's heat were independent and second order in the jump, the rate would go as
step_size² / update interval (the diffusion coefficient of w) and halving the step would quarter
it; the measured ratio is printed against that.

    python validation/random_walk_heating.py   (about 1 minute)
"""

import json
import os

import numpy as np

import openmm_mpc
from openmm_mpc import ConstantIdentity, PeriodicBox, RandomWalkIdentity, SlabGeometry
from openmm_mpc.run.progress import StepProgress

from _common import parser_for, prepare_outputs, replacing, temperature_now

CASES = {"constant w = 0.5": ConstantIdentity(0.5),
         "random walk, step 0.1 every 10 steps": RandomWalkIdentity(0.1, update_interval=10),
         "random walk, step 0.05 every 10 steps": RandomWalkIdentity(0.05, update_interval=10)}


def heating(name, identity, intervals, seed):
    scene = openmm_mpc.Scene.default().replace(box=PeriodicBox(4.2, 4.2, 4.2), geometry=SlabGeometry(0.0, 0.0),
                                               identity=identity, seed=seed)
    model = openmm_mpc.build_model(scene)
    simulation = model.create_simulation()
    interval = scene.collision.collision_interval
    equilibration = 3000 - simulation.currentStep % interval
    simulation.reporters.append(StepProgress(equilibration + intervals * interval, f"random_walk_heating {name}"))
    simulation.step(equilibration)  # equilibrate; stop just before a collision step
    temperatures = []
    for _ in range(intervals * interval):
        simulation.step(1)
        temperatures.append(temperature_now(simulation, model.masses))
    by_step = np.array(temperatures).reshape(intervals, interval)
    times = np.arange(interval) * scene.run.time_step
    slopes = [np.polyfit(times, row, 1)[0] for row in by_step]
    return {"T_after_collision_K": float(by_step[:, 0].mean()), "T_mean_K": float(by_step.mean()),
            "heating_K_per_ps": float(np.mean(slopes)),
            "heating_error_K_per_ps": float(np.std(slopes, ddof=1) / np.sqrt(intervals)),
            "T_by_step_K": by_step.mean(0).round(2).tolist()}


def main():
    parser = parser_for(__doc__)
    parser.add_argument("--intervals", type=int, default=20)
    parser.add_argument("--seed", type=int, default=5)
    parser.add_argument("--out", default=os.path.join(os.path.dirname(os.path.abspath(__file__)), "results",
                                                      "random_walk_heating.json"))
    args = parser.parse_args()
    prepare_outputs(args, args.out)
    results = {}
    for name, identity in CASES.items():
        results[name] = heating(name, identity, args.intervals, args.seed)
        row = results[name]
        print(f"{name}: T after collision {row['T_after_collision_K']:.1f} K, mean {row['T_mean_K']:.1f} K, "
              f"heating {row['heating_K_per_ps']:.1f} +- {row['heating_error_K_per_ps']:.1f} K/ps", flush=True)
    fast, slow = (results[name]["heating_K_per_ps"] for name in list(CASES)[1:])
    results["rate_ratio_step_0.1_over_0.05"] = fast / slow
    with replacing(args.out), open(args.out, "w") as stream:
        json.dump(results, stream, indent=1)
    print(f"rate ratio (step 0.1 / step 0.05): {fast / slow:.2f} (4 if the heating went as the diffusion of w, 2 if linear in the step)")


if __name__ == "__main__":
    main()
