"""A sphere grown to twice its radius during a run keeps the temperature (issue 15, item 3).

The default fluid, collision and MBS thermostat in a 5.6 nm cube (8³ cells of 0.7 nm, 3,575
particles) with an atomistic sphere of R = 0.7 nm and a 0.7 nm shell, native backend on the CPU
platform. After 5 ps at R = 0.7 nm a :class:`~openmm_mpc.run.region.RegionSchedule` grows R
linearly to 1.4 nm over ``--duration`` ps (updates every 10 steps); the kinetic temperature is
sampled every 0.1 ps and averaged over reports of ``--report`` ps. A static run (no growth) of the
same length and seed measures the noise of a report; the faster growths (``--fast``) show what the
test would catch: MPC particles that become atomistic overlap, and the capped core turns the
overlap into heat faster than the thermostat removes it when the region grows quickly.

    python validation/region_growth.py   (about 1 minute)
"""

import json
import os

import numpy as np

from openmm_mpc import PeriodicBox, Scene, SphereGeometry, build_model
from openmm_mpc.run.progress import StepProgress
from openmm_mpc.run.region import RegionSchedule

from _common import parser_for, prepare_outputs, replacing, temperature_now

TEMPERATURE = 150.0


def report_temperatures(duration, grow_over, seed, report):
    """Mean T (K) of each ``report`` ps over ``duration`` ps, the region growing over ``grow_over`` ps (None: static)."""
    scene = Scene.formula_matched().replace(box=PeriodicBox(5.6, 5.6, 5.6), geometry=SphereGeometry(0.7, 0.7),
                                    backend="native", platform="CPU", seed=seed)
    model = build_model(scene)
    simulation = model.create_simulation()
    samples_per_report = int(round(report / 0.1))
    n_reports = int(round(duration / report))
    simulation.reporters.append(StepProgress(500 + 10 * samples_per_report * n_reports,
                                             f"region_growth {grow_over or 'static'} ps seed {seed}"))
    simulation.step(500)
    if grow_over is not None:
        RegionSchedule(model, SphereGeometry(1.4, 0.7), grow_over).attach(simulation)
    samples = []
    for _ in range(samples_per_report * n_reports):
        simulation.step(10)
        samples.append(temperature_now(simulation, model.masses))
    return np.reshape(samples, (n_reports, samples_per_report)).mean(1), model.scene.geometry.atomistic_radius


def main():
    parser = parser_for(__doc__)
    parser.add_argument("--duration", type=float, default=50.0, help="growth time, ps (default 50)")
    parser.add_argument("--report", type=float, default=5.0, help="report window, ps (default 5)")
    parser.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    parser.add_argument("--fast", type=float, nargs="*", default=[5.0, 0.5], help="faster growth times, ps")
    parser.add_argument("--out", default=os.path.join(os.path.dirname(os.path.abspath(__file__)), "results",
                                                      "region_growth.json"))
    args = parser.parse_args()
    prepare_outputs(args, args.out)
    results = {"temperature_K": TEMPERATURE, "report_ps": args.report, "runs": []}
    cases = [(None, seed) for seed in args.seeds] + [(args.duration, seed) for seed in args.seeds]
    cases += [(fast, args.seeds[0]) for fast in args.fast]
    for grow_over, seed in cases:
        temperatures, radius = report_temperatures(args.duration, grow_over, seed, args.report)
        deviation = np.abs(temperatures / TEMPERATURE - 1.0)
        results["runs"].append({"grow_over_ps": grow_over, "seed": seed, "final_radius_nm": radius,
                                "report_T_K": temperatures.round(3).tolist(),
                                "max_deviation_percent": float(100 * deviation.max()),
                                "report_std_percent": float(100 * temperatures.std(ddof=1) / TEMPERATURE)})
        print(f"{'static' if grow_over is None else f'grow over {grow_over:g} ps'}, seed {seed}: T per report "
              f"{temperatures.min():.2f} to {temperatures.max():.2f} K, max |T/T0 - 1| {100 * deviation.max():.2f}%, "
              f"std {100 * temperatures.std(ddof=1) / TEMPERATURE:.2f}%, final R {radius:g} nm", flush=True)
    with replacing(args.out), open(args.out, "w") as stream:
        json.dump(results, stream, indent=1)


if __name__ == "__main__":
    main()
