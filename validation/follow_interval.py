"""How far a region that follows a group lags it when it moves every k steps (issue 15, item 2).

The default fluid, collision and MBS thermostat in a 5.6 nm cube (8³ cells of 0.7 nm, 3,575
particles) with an atomistic sphere of R = 0.7 nm and a 0.7 nm shell, native backend on the CPU
platform. After 5 ps the group is chosen: the particle nearest the centre (a one-bead "solute",
the fastest group there is) or the 13 nearest ones. A :class:`~openmm_mpc.run.region.RegionFollower`
then moves the sphere onto the group's minimum-image centre of mass every k steps, for
``--ps`` ps at each k (after its first move) and seed. Every step the lag |c_region − c_group| is measured, and compared with the
bound it must keep: the largest displacement of the group's centre over k − 1 steps (the region
was put on the group at most k − 1 steps before). The kinetic temperature of the run and the
fraction of steps on which the group's centre is farther than R from the region's centre (the
"solute" outside the atomistic core) are reported too.

    python validation/follow_interval.py   (about 2 minutes)
"""

import itertools
import json
import os

import numpy as np
from openmm import unit

from openmm_mpc import PeriodicBox, Scene, SphereGeometry, build_model
from openmm_mpc.physics.geometry import minimum_image
from openmm_mpc.run.progress import StepProgress
from openmm_mpc.run.region import RegionFollower, group_center

from _common import parser_for, prepare_outputs, replacing, temperature_now

BOX = (5.6, 5.6, 5.6)


def positions_now(simulation):
    return simulation.context.getState(getPositions=True).getPositions(asNumpy=True).value_in_unit(unit.nanometer)


def follow(interval, group_size, steps, seed):
    """Lag statistics (nm) of a sphere following the ``group_size`` particles nearest its centre every ``interval`` steps."""
    scene = Scene.formula_matched().replace(box=PeriodicBox(*BOX), geometry=SphereGeometry(0.7, 0.7), backend="native",
                                    platform="CPU", seed=seed)
    model = build_model(scene)
    simulation = model.create_simulation()
    simulation.reporters.append(StepProgress(500 + interval + steps, f"follow_interval k={interval} group {group_size}"))
    simulation.step(500)
    box = np.asarray(BOX)
    start = positions_now(simulation)
    distance = np.linalg.norm(minimum_image(start - np.asarray(model.scene.geometry.center), box), axis=1)
    atoms = np.argsort(distance)[:group_size]
    masses = model.masses[atoms]
    RegionFollower(model, atoms, interval=interval).attach(simulation)
    simulation.step(interval)  # the first move: from here on the region is where it was last put
    centers, regions, temperatures = [], [], []
    for _ in range(steps):
        simulation.step(1)
        centers.append(group_center(positions_now(simulation)[atoms], masses, box))
        regions.append(model.scene.geometry.center)
        temperatures.append(temperature_now(simulation, model.masses))
    centers, regions = np.array(centers), np.array(regions)
    lag = np.linalg.norm(minimum_image(centers - regions, box), axis=1)
    # The bound: the group's largest displacement over interval - 1 steps (0 for k = 1).
    shift = interval - 1
    drift = (np.linalg.norm(minimum_image(centers[shift:] - centers[:len(centers) - shift], box), axis=1)
             if shift else np.zeros(1))
    return {"interval": interval, "group_size": group_size, "seed": seed, "steps": steps,
            "mean_lag_nm": float(lag.mean()), "max_lag_nm": float(lag.max()),
            "max_drift_over_k_minus_1_steps_nm": float(drift.max()),
            "lag_exceeds_drift_bound_steps": int(np.sum(lag > drift.max() + 1e-9)),
            "outside_core_fraction": float(np.mean(lag > model.scene.geometry.atomistic_radius)),
            "mean_temperature_K": float(np.mean(temperatures))}


def main():
    parser = parser_for(__doc__)
    parser.add_argument("--ps", type=float, default=10.0, help="length of each run after the 5 ps start, ps (default 10)")
    parser.add_argument("--intervals", type=int, nargs="+", default=[1, 2, 5, 10, 20, 50])
    parser.add_argument("--groups", type=int, nargs="+", default=[1, 13], help="group sizes (default 1 13)")
    parser.add_argument("--seeds", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--out", default=os.path.join(os.path.dirname(os.path.abspath(__file__)), "results",
                                                      "follow_interval.json"))
    args = parser.parse_args()
    prepare_outputs(args, args.out)
    steps = int(round(args.ps / 0.01))
    runs = []
    for group, interval, seed in itertools.product(args.groups, args.intervals, args.seeds):
        result = follow(interval, group, steps, seed)
        runs.append(result)
        print(f"group {group:2d}, k = {interval:2d}, seed {seed}: lag mean {result['mean_lag_nm']:.4f} nm, max "
              f"{result['max_lag_nm']:.4f} nm (bound {result['max_drift_over_k_minus_1_steps_nm']:.4f} nm, "
              f"{result['lag_exceeds_drift_bound_steps']} steps over it), outside R "
              f"{100 * result['outside_core_fraction']:.1f}% of steps, T {result['mean_temperature_K']:.2f} K",
              flush=True)
    with replacing(args.out), open(args.out, "w") as stream:
        json.dump({"box_nm": BOX, "atomistic_radius_nm": 0.7, "buffer_width_nm": 0.7, "runs": runs}, stream, indent=1)


if __name__ == "__main__":
    main()
