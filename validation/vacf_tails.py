"""Validation: the hydrodynamic t^(−3/2) tail of the VACF survives intermediate identities (the seed's test).

Systems, each a cubic periodic box of one fluid (``--scene``: ``formula_matched``, ρ* = 0.8, 150 K,
0.7 nm cells, the fluid of the runs before issue 14; or ``default``, the default scene's measured
match, ρ* = 0.79, 154 K, 0.632 nm cells), argon, native backend:

- ``mpc``: every particle w = 0 (pure MPC with the matched parameters);
- ``w0.25``, ``w0.5``, ``w0.75``: every particle a constant intermediate identity (LJ forces scaled
  by w², cells collide with P = 1 − w);
- ``random_walk``: each particle's w random-walks in [0, 1] (step 0.1 every 10 MD steps);
- ``lj``: every particle w = 1 (plain OpenMM NonbondedForce, NVE after a rescaling equilibration).

For each: the VACF (package reporter, every sample an origin, block errors), D from its integral,
ν from the transverse current at k = 2π/L (package reporter), and the predicted tail from the
measured D and ν:

- continuum (docs/theory.md §7.1): C(t)/C(0) = (2/(3n)) [4π(D + ν)t]^(−3/2);
- periodic box: the same from the discrete transverse modes without k = 0,
  (2/(3N)) Σ_{k≠0} e^{−(D+ν)k²t}; for t ≪ L²/(D+ν) it is the continuum form minus 2/(3N).

The fit window (``--fit-window``, default 5–12 ps) is fixed on the command line before a run and
recorded in its JSON; the VACF is kept to ``--max-lag-ps`` (default 15 ps, at least the window's end).

Acceptance (issue 5): exponent fitted in a stated window −1.5 ± 0.2, amplitude within 30% of the
prediction. The exponent is fitted to C(t) + 2/(3N), which removes the one finite-box term that is
known exactly (total momentum is conserved, so the k = 0 mode is missing); the raw fit is reported
beside it. Both are weighted least-squares fits of A t^p to the values (not their logarithms: the
noisy tail has negative points), with the block errors; the block spread of the exponent is given too.

    python validation/vacf_tails.py [--systems ...] [--sample-ps 1000] [--box 7.0]   (about 35 min)
    python validation/vacf_tails.py --quick                                          (about 4 min)
    python validation/vacf_tails.py --scene default --systems random_walk --box 13.904 --fit-window 8 20 \
        --max-lag-ps 25 --thermostat-passes 27 --sample-ps 500 --seed S        (the issue-14 runs)
    python validation/vacf_tails.py --redraw results/A.json [B.json ...] --figure F.png  (seconds: no run)

The exponent is :func:`openmm_mpc.transport.tails.fit_tail`'s: where the tail changes sign in the
window there is no exponent, and the JSON and the figure say why (``fit_reason``) instead of NaN.
"""

import json
import os
import sys
import time

import numpy as np

import openmm_mpc
from openmm_mpc.run.progress import StepProgress
from openmm_mpc import ConstantIdentity, PeriodicBox, RandomWalkIdentity
from openmm_mpc._units import BOLTZMANN
from openmm_mpc.analysis.correlation import TransverseCurrentReporter, VelocityAutocorrelationReporter
from openmm_mpc.transport.campaigns.measure import equilibrate_temperature
from openmm_mpc.transport.tails import continuum_tail, fit_tail, periodic_box_tail

from _common import parser_for, replacing, prepare_outputs
from _vacf_figure import entries_from_results, plot_tails

SYSTEMS = {
    "mpc": ConstantIdentity(0.0),
    "w0.25": ConstantIdentity(0.25),
    "w0.5": ConstantIdentity(0.5),
    "w0.75": ConstantIdentity(0.75),
    "random_walk": RandomWalkIdentity(0.1, update_interval=10),
    "lj": ConstantIdentity(1.0),
}
SAMPLE_STEPS = 10  # 0.1 ps between samples
MAX_LAG_PS = 15.0
FIT_WINDOW_PS = (5.0, 12.0)  # after the kinetic and cage decay of the LJ-like systems (measured), before box sound echoes
SCENES = {"formula_matched": openmm_mpc.Scene.formula_matched, "default": openmm_mpc.Scene.default}
N_BLOCKS = 10


def system_scene(name, box_length, thermostat_passes=None, threads=None, seed=None, scene_name="formula_matched"):
    """The scene of system ``name`` (:data:`SYSTEMS`) in a cube of ``box_length`` nm: ``scene_name``'s
    fluid, with the thermostat's passes, the threads and the seed where given."""
    scene = SCENES[scene_name]().replace(box=PeriodicBox(box_length, box_length, box_length),
                                               identity=SYSTEMS[name])
    if threads is not None:
        scene = scene.replace(execution=scene.execution.replace(threads=threads))
    if seed is not None:
        scene = scene.replace(seed=seed)
    if thermostat_passes is not None:
        collision = scene.collision
        scene = scene.replace(collision=collision.replace(
            thermostat=collision.thermostat.replace(passes_between_collisions=thermostat_passes)))
    return scene


def run_system(name, box_length, sample_ps, equilibration_ps, progress, thermostat_passes=None, threads=None,
               seed=None, scene_name="formula_matched", fit_window=FIT_WINDOW_PS, max_lag_ps=MAX_LAG_PS):
    scene = system_scene(name, box_length, thermostat_passes, threads, seed, scene_name)
    model = openmm_mpc.build_model(scene)
    simulation = model.create_simulation()
    dt = scene.run.time_step
    equilibration = int(round(equilibration_ps / dt))
    if model.fully_atomistic:
        equilibrate_temperature(model, simulation, equilibration)  # NVE: no thermostat, rescale to T first
    else:
        simulation.step(equilibration)
    max_lag = int(round(max_lag_ps / (SAMPLE_STEPS * dt)))
    samples = int(round(sample_ps / (SAMPLE_STEPS * dt)))
    block = samples // N_BLOCKS
    start = simulation.currentStep
    vacf = VelocityAutocorrelationReporter(SAMPLE_STEPS, max_lag, block, N_BLOCKS, start_step=start)
    current = TransverseCurrentReporter(model.masses, box_length, SAMPLE_STEPS, start_step=start)
    simulation.reporters += [vacf, current, StepProgress(samples * SAMPLE_STEPS, f"vacf_tails {name}")]
    wall = time.perf_counter()
    chunk = max(SAMPLE_STEPS, samples * SAMPLE_STEPS // 20)
    done = 0
    while done < samples * SAMPLE_STEPS:
        simulation.step(min(chunk, samples * SAMPLE_STEPS - done))
        done = simulation.currentStep - start
        progress(f"{name}: {done * dt:.0f}/{sample_ps:.0f} ps, {time.perf_counter() - wall:.0f} s")
    wall = time.perf_counter() - wall
    result = analyse(name, scene, model, vacf, current, wall, fit_window)
    result["scene"] = scene_name
    return result


def analyse(name, scene, model, vacf, current, wall, fit_window=FIT_WINDOW_PS):
    dt = scene.run.time_step
    times = vacf.lag_times(dt)
    normalized, error = vacf.normalized()
    diffusion = vacf.diffusion(dt)
    nu = current.kinematic_viscosity(dt, vacf.max_lag)
    n_particles = scene.n_particles
    box = scene.box.lengths
    number_density = n_particles / np.prod(box)
    temperature = vacf.vacf()[0] * scene.lennard_jones.mass / BOLTZMANN
    window = (times >= fit_window[0]) & (times <= fit_window[1])
    continuum = continuum_tail(times[1:], diffusion.value, nu.value, number_density)
    lattice = periodic_box_tail(times[1:], diffusion.value, nu.value, box, n_particles)
    offset = 2.0 / (3.0 * n_particles)
    result = {"system": name, "identity": scene.identity.to_dict(), "collision": scene.collision.to_dict(), "n_particles": n_particles,
              "seed": scene.run.seed, "box_nm": list(box), "sampled_ps": vacf.n_samples * SAMPLE_STEPS * dt,
              "time_origins": vacf.n_samples, "sample_interval_ps": SAMPLE_STEPS * dt, "n_blocks": N_BLOCKS,
              "wall_seconds": wall, "temperature_K": float(temperature),
              "D_nm2_per_ps": diffusion.value, "D_error": diffusion.error,
              "nu_nm2_per_ps": nu.value, "nu_error": nu.error, "fit_window_ps": list(fit_window),
              "k0_offset": offset}
    blocks = vacf.block_vacfs()
    fit = fit_tail(times, normalized + offset, error, fit_window)
    raw = fit_tail(times, normalized, error, fit_window)
    # Block spread: each block fitted with the block-to-block scatter as its per-point error; blocks
    # without a fit (their tail changes sign) are counted, not averaged in.
    block_error = error * np.sqrt(blocks.shape[0])
    block_fits = [fit_tail(times, block / block[0] + offset, block_error, fit_window) for block in blocks]
    block_exponents = [block_fit.exponent for block_fit in block_fits if block_fit.ok]
    spread = (float(np.std(block_exponents, ddof=1) / np.sqrt(len(block_exponents)))
              if fit.ok and len(block_exponents) >= 3 else None)
    predicted_lattice = lattice[window[1:]]
    predicted_continuum = continuum[window[1:]]
    weights = 1 / error[window] ** 2
    amplitude = float(np.sum(weights * normalized[window] * predicted_lattice) / np.sum(weights * predicted_lattice**2))
    amplitude_continuum = float(np.sum(weights * (normalized[window] + offset) * predicted_continuum)
                                / np.sum(weights * predicted_continuum**2))
    block_amplitudes = [np.sum(weights * (block[window] / block[0]) * predicted_lattice)
                        / np.sum(weights * predicted_lattice**2) for block in vacf.block_vacfs()]
    result.update({**fit.to_json(), "exponent_error_blocks": spread, "blocks_fitted": len(block_exponents),
                   "exponent_raw": raw.exponent, "exponent_raw_error_fit": raw.exponent_error,
                   "exponent_raw_reason": raw.reason,
                   "amplitude_over_periodic_prediction": amplitude,
                   "amplitude_error": float(np.std(block_amplitudes, ddof=1) / np.sqrt(len(block_amplitudes))),
                   "amplitude_over_continuum_prediction_k0_corrected": amplitude_continuum,
                   "exponent_pass": bool(fit.ok and abs(fit.exponent + 1.5) <= 0.2),
                   "amplitude_pass": bool(abs(amplitude - 1) <= 0.3),
                   "_blocks": (blocks / blocks[:, :1]).tolist(),  # each block normalised, for pooling runs
                   "_t": times.tolist(), "_c": normalized.tolist(), "_err": error.tolist(),
                   "_continuum": [float("nan")] + continuum.tolist(), "_lattice": [float("nan")] + lattice.tolist()})
    return result


def as_entry(result):
    """A run's result in the form :func:`_vacf_figure.plot_tails` draws (its curves as arrays)."""
    entry = {key: value for key, value in result.items() if not key.startswith("_")}
    entry.update({key[1:]: np.asarray(value, dtype=float) for key, value in result.items() if key.startswith("_")})
    return entry


def plot(entries, path, suptitle=None):
    with replacing(path):
        plot_tails(entries, path, suptitle)


def main():
    parser = parser_for(__doc__)
    parser.add_argument("--systems", nargs="+", default=list(SYSTEMS), choices=list(SYSTEMS))
    parser.add_argument("--scene", choices=list(SCENES), default="formula_matched",
                        help="the fluid (default: formula_matched, the fluid of the runs before issue 14)")
    parser.add_argument("--box", type=float, default=7.0,
                        help="cubic box edge, nm (a multiple of the scene's cell: 0.7 nm, or 0.632 nm for default)")
    parser.add_argument("--fit-window", type=float, nargs=2, default=list(FIT_WINDOW_PS), metavar=("START", "END"),
                        help="the exponent's fit window in ps, fixed before the run (default: 5 12)")
    parser.add_argument("--max-lag-ps", type=float, default=MAX_LAG_PS,
                        help="longest VACF lag kept, ps (default: 15; at least the fit window's end)")
    parser.add_argument("--sample-ps", type=float, default=600.0, help="sampled time per system, ps")
    parser.add_argument("--equilibration-ps", type=float, default=20.0)
    parser.add_argument("--quick", action="store_true", help="300 ps per system, for a look (large error bars)")
    parser.add_argument("--thermostat-passes", type=int, default=None,
                        help="thermostat passes between collisions (default: the default scene's, 2; the runs "
                             "before they existed had 0)")
    parser.add_argument("--threads", type=int, default=None,
                        help="threads of the CPU platform (default: OpenMM's choice, all cores)")
    parser.add_argument("--seed", type=int, default=None,
                        help="the run's random seed (default: the default scene's), for independent repeats")
    parser.add_argument("--out", default=os.path.join(os.path.dirname(__file__), "results", "vacf_tails.json"))
    parser.add_argument("--figure", default=os.path.join(os.path.dirname(__file__), "..", "docs", "figures",
                                                         "vacf_tails.png"))
    parser.add_argument("--redraw", nargs="+", metavar="RESULTS.json",
                        help="draw --figure from stored results (each JSON with its *_curves.npz) and run nothing")
    args = parser.parse_args()
    if args.redraw:
        prepare_outputs(args, args.figure)
        try:
            entries = [entry for path in args.redraw for entry in entries_from_results(path)]
            entries.sort(key=lambda entry: (list(SYSTEMS).index(entry["system"]), entry["box_nm"][0]))
        except ValueError as error:
            raise SystemExit(str(error)) from None
        plot(entries, args.figure, "stored results: " + ", ".join(os.path.basename(path) for path in args.redraw))
        return
    start, end = args.fit_window
    if not 0 < start < end <= args.max_lag_ps:
        raise SystemExit(f"--fit-window: needs 0 < START < END <= --max-lag-ps ({args.max_lag_ps:g}); "
                         f"got {start:g} {end:g}")
    curves = os.path.splitext(args.out)[0] + "_curves.npz"
    prepare_outputs(args, args.out, args.figure, curves)
    sample_ps = 300.0 if args.quick else args.sample_ps

    def progress(message):
        print(message, file=sys.stderr, flush=True)

    results = [run_system(name, args.box, sample_ps, args.equilibration_ps, progress, args.thermostat_passes,
                          args.threads, args.seed, args.scene, (start, end), args.max_lag_ps)
               for name in args.systems]
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    plot([as_entry(result) for result in results], args.figure)
    public = [{key: value for key, value in result.items() if not key.startswith("_")} for result in results]
    with replacing(curves):
        np.savez(curves,  # the curves, for a later re-analysis
                 **{f"{result['system']}_{key[1:]}": np.array(value) for result in results
                    for key, value in result.items() if key.startswith("_")})
    with replacing(args.out), open(args.out, "w") as stream:
        json.dump(public, stream, indent=2)
    for result in public:
        print(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
