"""Why the random walk in w runs hot (issue 5), and the cell thermostat that holds it at T (issue 14, item 5).

Pure-identity cubic boxes (4.2 nm, 1,508 particles; no slab) of the default fluid, with every
particle's w either constant (0.5) or random-walking (reflecting Gaussian steps of ``step_size``
every 10 MD steps). At every collision step (every 30 steps, 0.3 ps) each cell either collides or,
with the default ``buffer_cells=True``, is rescaled by the MBS thermostat (in per-particle mode
every cell with 0 < w_cm < 1 is a "buffer" cell), so T is back near T0 right after a collision.
``passes`` more thermostat passes per collision period rescale those cells again, on fresh grids
and without rotation, between collisions (``MBSThermostat.passes_between_collisions``; 29: every
MD step). Each case records T at every MD step over ``--intervals`` collision intervals and reports:

- ``T_mean_K`` and its departure from T0 (the target of issue 14: under 1%);
- the drift: the slope of the per-interval mean T over the run, times the run's length;
- the heating rate between two thermostat events: a line fitted to T in each stretch of at
  least 2 samples without an event, the mean of the slopes (none when every step has one).

A jump of w changes the pair energies w_i w_j U_ij of a configuration that had relaxed under the
old weights (force interpolation has no potential that the jump would conserve); the excess relaxes
into heat. If each jump's heat were independent and second order in the jump, the rate would go as
step_size² / update interval (the diffusion coefficient of w) and halving the step would quarter
it; the measured ratio is printed against that. The cell rescaling conserves each cell's momentum,
so it removes the heat without removing momentum transport (the VACF tail: validation/vacf_tails.py).

    python validation/random_walk_heating.py [--threads 1]   (about 1 minute)

``--scene default`` runs the default scene's fluid instead (ρ* = 0.79, 154 K, 28-step collisions,
a 4.424 nm box of 7 cells of 0.632 nm) for the random walk without passes and with 27 (every step),
into ``results/random_walk_heating_default.json``.
"""

import json
import os

import numpy as np

import openmm_mpc
from openmm_mpc import ConstantIdentity, PeriodicBox, RandomWalkIdentity, SlabGeometry
from openmm_mpc.physics.collision import thermostat_pass_step
from openmm_mpc.run.progress import StepProgress

from _common import parser_for, prepare_outputs, replacing, temperature_now

WALK = RandomWalkIdentity(0.1, update_interval=10)  # the seed's walk (vacf_tails.py's random_walk)
# name: (identity, thermostat passes between collisions)
CASES = {"constant w = 0.5": (ConstantIdentity(0.5), 0),
         "random walk, step 0.1 every 10 steps": (WALK, 0),
         "random walk, step 0.05 every 10 steps": (RandomWalkIdentity(0.05, update_interval=10), 0),
         "random walk, step 0.1, 2 passes (the default scene's)": (WALK, 2),
         "random walk, step 0.1, 14 passes (every 2 steps)": (WALK, 14),
         "random walk, step 0.1, 29 passes (every step)": (WALK, 29),
         "constant w = 0.5, 29 passes (every step)": (ConstantIdentity(0.5), 29)}
#: The cases on the default scene's fluid (its collision period is 28 steps: 27 passes is every step).
DEFAULT_CASES = {"random walk, step 0.1 every 10 steps": (WALK, 0),
                 "random walk, step 0.1, 27 passes (every step)": (WALK, 27)}
SCENES = {"formula_matched": (openmm_mpc.Scene.formula_matched, 6, CASES),
          "default": (openmm_mpc.Scene.default, 7, DEFAULT_CASES)}  # scene, box edge in cells, cases
MIN_STRETCH = 2  # samples between two thermostat events needed for a heating rate (2: a finite difference)


def case_scene(identity, passes, seed, threads=None, scene_name="formula_matched"):
    """The pure-identity cube of the scene's fluid (4.2 nm for formula_matched, 4.424 nm for default) with
    ``passes`` thermostat passes per collision period."""
    make, cells, _ = SCENES[scene_name]
    scene = make()
    collision = scene.collision.replace(thermostat=scene.collision.thermostat.replace(passes_between_collisions=passes))
    edge = round(cells * scene.collision.cell_size, 6)
    scene = scene.replace(box=PeriodicBox(edge, edge, edge), geometry=SlabGeometry(0.0, 0.0), identity=identity,
                          collision=collision, seed=seed)
    return scene if threads is None else scene.replace(execution=scene.execution.replace(threads=threads))


def event_offsets(interval, passes):
    """Offsets in a collision period (0 … n − 1) whose sample is the first after a thermostat event."""
    return [0] + [offset for offset in range(1, interval) if thermostat_pass_step(interval + offset, interval, passes)]


def heating_between_events(by_step, time_step, events):
    """Mean slope (K/ps) of T over the stretches between thermostat events and its standard error;
    (None, None) when no stretch has ``MIN_STRETCH`` samples."""
    bounds = list(events) + [by_step.shape[1]]
    slopes = []
    for begin, end in zip(bounds[:-1], bounds[1:]):
        if end - begin >= MIN_STRETCH:
            times = np.arange(end - begin) * time_step
            slopes += [np.polyfit(times, row[begin:end], 1)[0] for row in by_step]
    if not slopes:
        return None, None
    return float(np.mean(slopes)), float(np.std(slopes, ddof=1) / np.sqrt(len(slopes)))


def heating(name, identity, passes, intervals, seed, threads=None, scene_name="formula_matched"):
    """T at every MD step of ``intervals`` collision periods after 30 ps, and what the module docstring lists."""
    scene = case_scene(identity, passes, seed, threads, scene_name)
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
    dt = scene.run.time_step
    rate, rate_error = heating_between_events(by_step, dt, event_offsets(interval, passes))
    interval_means = by_step.mean(1)
    centres = (np.arange(intervals) + 0.5) * interval * dt
    (slope, _), covariance = np.polyfit(centres, interval_means, 1, cov=True)
    run_ps = intervals * interval * dt
    t0 = scene.state.temperature
    # Interval means are nearly independent (the thermostat acts at least every 0.3 ps).
    mean_error = float(interval_means.std(ddof=1) / np.sqrt(intervals))
    return {"thermostat_passes": passes, "T0_K": t0, "run_ps": run_ps,
            "T_after_collision_K": float(by_step[:, 0].mean()), "T_mean_K": float(by_step.mean()),
            "T_mean_error_K": mean_error, "T_mean_departure_percent": float(100 * (by_step.mean() / t0 - 1)),
            "drift_over_run_K": float(slope * run_ps), "drift_error_K": float(np.sqrt(covariance[0, 0]) * run_ps),
            "heating_K_per_ps": rate, "heating_error_K_per_ps": rate_error,
            "T_by_step_K": by_step.mean(0).round(2).tolist()}


def main():
    parser = parser_for(__doc__)
    parser.add_argument("--intervals", type=int, default=100, help="collision periods sampled per case (0.3 ps each)")
    parser.add_argument("--seed", type=int, default=5)
    parser.add_argument("--scene", choices=list(SCENES), default="formula_matched",
                        help="the fluid (default: formula_matched, the fluid of the runs before issue 14)")
    parser.add_argument("--threads", type=int, default=None, help="threads of the CPU platform (default: OpenMM's)")
    parser.add_argument("--out", default=None,
                        help="JSON (default: results/random_walk_heating.json, _default before .json for --scene default)")
    args = parser.parse_args()
    if args.out is None:
        args.out = os.path.join(os.path.dirname(os.path.abspath(__file__)), "results",
                                "random_walk_heating" + ("_default" if args.scene == "default" else "") + ".json")
    cases = SCENES[args.scene][2]
    prepare_outputs(args, args.out)
    results = {}
    for name, (identity, passes) in cases.items():
        results[name] = row = heating(name, identity, passes, args.intervals, args.seed, args.threads, args.scene)
        rate = ("no stretch without a thermostat event" if row["heating_K_per_ps"] is None else
                f"{row['heating_K_per_ps']:.1f} +- {row['heating_error_K_per_ps']:.1f} K/ps")
        print(f"{name}: T after collision {row['T_after_collision_K']:.1f} K, mean {row['T_mean_K']:.2f} "
              f"+- {row['T_mean_error_K']:.2f} K ({row['T_mean_departure_percent']:+.2f}%), drift over "
              f"{row['run_ps']:.0f} ps {row['drift_over_run_K']:+.2f} +- {row['drift_error_K']:.2f} K, "
              f"heating between thermostat events {rate}", flush=True)
    if cases is CASES:
        fast, slow = (results[name]["heating_K_per_ps"] for name in list(CASES)[1:3])
        results["rate_ratio_step_0.1_over_0.05"] = fast / slow
        print(f"rate ratio (step 0.1 / step 0.05): {fast / slow:.2f} (4 if the heating went as the diffusion of w, "
              "2 if linear in the step)")
    with replacing(args.out), open(args.out, "w") as stream:
        json.dump(results, stream, indent=1)


if __name__ == "__main__":
    main()
