"""Error of refreshing the per-particle w of the reference LJ force only every k steps.

Runs the default scene with weight_refresh_interval = k and, at every step of a window, compares
the LJ forces the run uses (w as last refreshed) with those of the exact w(x) at the current
positions. Prints, per k, the RMS force error over particles with w > 0 relative to the RMS force,
the largest error relative to the RMS force, and the wall time per step of the measuring loop (with its
force comparisons: not an MD speed). The kinetic temperature of
every step of the window (blocks of 100 steps) must stay within ±5% of 150 K (``benchtools``: why
that band); a run that leaves it is named and the script exits with status 1.

    python benchmarks/weight_refresh_error.py [--intervals 1 2 5 10 20] [--steps 300] [--quick]

``--quick``: k = 1 and 5, 100 steps after 200.
"""

import time

import numpy as np
from openmm import unit

import benchtools
import openmm_mpc

FORCE = unit.kilojoule_per_mole / unit.nanometer


def lj_forces(context):
    return context.getState(getForces=True, groups={1}).getForces(asNumpy=True).value_in_unit(FORCE)


def measure(interval, steps, equilibration, threads, log):
    scene = openmm_mpc.Scene.default().replace(backend="reference", weight_refresh_interval=interval)
    model = openmm_mpc.build_model(scene)
    model.lj_force.setForceGroup(1)
    simulation = model.create_simulation(properties={"Threads": str(threads)})
    simulation.step(equilibration)
    sink = model.driver.weight_sinks[0]
    squared_error = squared_force = 0.0
    worst = 0.0
    run, temperatures = benchtools.Run.of(simulation), []
    start = time.perf_counter()
    for _ in range(steps):
        simulation.step(1)
        context = simulation.context
        temperatures.append(run.temperature())
        positions = context.getState(getPositions=True).getPositions(asNumpy=True).value_in_unit(unit.nanometer)
        held = model.driver.weights.copy()
        exact = scene.geometry.switching_weight(positions, scene.box.lengths)
        used = lj_forces(context)
        changed = np.nonzero(exact != held)[0]
        if changed.size:
            sink.update(exact, changed, context)
            reference = lj_forces(context)
            sink.update(held, changed, context)
        else:
            reference = used
        active = exact > 0
        squared_error += np.sum((used - reference)[active] ** 2)
        squared_force += np.sum(reference[active] ** 2)
        worst = max(worst, np.abs(used - reference)[active].max() / np.sqrt(np.mean(reference[active] ** 2)))
    elapsed = time.perf_counter() - start
    for block in np.array_split(temperatures, max(1, steps // 100)):
        log.add(f"k={interval}", block)
    return np.sqrt(squared_error / squared_force), worst, elapsed


def main():
    parser = benchtools.Parser(description=__doc__.splitlines()[0])
    parser.add_argument("--intervals", type=benchtools.positive_int, nargs="+", default=[1, 2, 5, 10, 20])
    parser.add_argument("--steps", type=benchtools.positive_int, default=300)
    parser.add_argument("--equilibration", type=benchtools.positive_int, default=300)
    parser.add_argument("--threads", type=benchtools.positive_int, default=2)
    parser.add_argument("--quick", action="store_true", help="k = 1 and 5, 100 steps after 200")
    args = parser.parse_args()
    if args.quick:
        args.intervals, args.steps, args.equilibration = [1, 5], 100, 200
    log = benchtools.TemperatureLog(openmm_mpc.Scene.default().state.temperature)
    print(f"{'k':>4} {'rms_rel_error':>14} {'max_error/rms_force':>20} {'ms/step':>8}")
    for interval in args.intervals:
        rms, worst, elapsed = measure(interval, args.steps, args.equilibration, args.threads, log)
        print(f"{interval:4d} {rms:14.3e} {worst:20.3e} {1e3 * elapsed / args.steps:8.2f}")
    log.check()


if __name__ == "__main__":
    benchtools.run_main(main)
