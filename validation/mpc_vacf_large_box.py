"""The pure-MPC VACF tail in a box large enough for its hydrodynamic regime (issue 5, docs §7).

In the 7 nm box of vacf_tails.py the matched MPC fluid shows no t^(−3/2) tail in 5–12 ps:
mpc_sound.py measured that its slow, strongly damped sound (c ≈ 0.23–0.34 nm/ps,
Γ ≈ 0.08–0.11 nm²/ps at k = 0.9–1.8 nm⁻¹) cancels the transverse tail there. The continuum
theory with those sound parameters puts the longitudinal term at −20 to −40% of the transverse
one at 5–25 ps, and below 10% only after about 30 ps; its apparent exponent in 30–80 ps is
−1.41 to −1.50 (validation/sound_window.py, with the two measured (c, Γ) pairs). So the window is fixed before the run at
**30–80 ps**, and the box must keep both finite-size effects out of it:

- transverse: the lattice sum departs from the continuum by 2 e^{−L²/(4(D+ν)t)} besides the
  known −2/(3N); at L = 33.6 nm, t = 80 ps that is e^{−26};
- longitudinal: a sound pulse returns after L/c ≈ 100–150 ps at L = 33.6 nm.

The run: the matched MPC fluid alone in a cube of 48 cells (33.6 nm, 772,000 particles at
n = 20.35 nm⁻³), streamed one MD step of 0.3 ps per collision (exact for free particles), the
VACF accumulated on the fly with every collision a time origin and about 60 logarithmically
spaced lags to 100 ps (package reporter, ``lags=``), errors from 10 blocks. D is the Green–Kubo
integral of the measured VACF; ν is the periodic-forcing value of the matched set measured by
mpc_viscosity.py (its JSON). The prediction is the
lattice sum (2/(3N)) Σ_{k≠0} e^{−(D+ν)k²t}; the exponent is fitted to C(t) + 2/(3N) as in
vacf_tails.py.

    python validation/mpc_vacf_large_box.py [--cells 48] [--sample-ps 3000]   (about 45 minutes)
    python validation/mpc_vacf_large_box.py --cells 20 --sample-ps 300          (a 2-minute check)
    python validation/mpc_vacf_large_box.py --redraw                            (the figure from the JSON)
"""

import json
import os
import time

import numpy as np

import openmm_mpc
from openmm_mpc.analysis.correlation import VelocityAutocorrelationReporter
from openmm_mpc.model import build_model
from openmm_mpc.run.progress import StepProgress
from openmm_mpc.transport.campaigns.calibration import pure_mpc_cube
from openmm_mpc.transport.tails import continuum_tail, fit_tail, periodic_box_tail

from _common import parser_for, replacing, prepare_outputs
from _vacf_figure import plot_tails

HERE = os.path.dirname(os.path.abspath(__file__))
FIT_WINDOW_PS = (30.0, 80.0)
EARLIER_WINDOWS_PS = ((5.0, 12.0), (10.0, 25.0), (20.0, 50.0))  # for comparison, not acceptance
N_BLOCKS = 10


def sparse_lags(max_lag, dense_until=20, count=60):
    """Every lag up to ``dense_until`` samples, then about ``count`` in all, logarithmically spaced."""
    tail = np.unique(np.round(np.geomspace(dense_until, max_lag, count - dense_until)).astype(np.int64))
    return np.unique(np.concatenate([np.arange(dense_until), tail]))


def matched_viscosity():
    """(ν, error, source): the matched set's periodic-forcing ν measured by mpc_viscosity.py, the
    error-weighted mean of its two wave numbers."""
    path = os.path.join(HERE, "results", "mpc_viscosity.json")
    if not os.path.exists(path):
        raise SystemExit(f"{path} is missing: run validation/mpc_viscosity.py first (3 minutes)")
    with open(path) as stream:
        matched = {entry["set"]: entry for entry in json.load(stream)}["matched"]
    values = np.array([v["nu_nm2_per_ps"] for v in matched["viscosity"]])
    weights = np.array([1 / v["nu_error"] ** 2 for v in matched["viscosity"]])
    return (float(np.sum(weights * values) / weights.sum()), float(1 / np.sqrt(weights.sum())),
            "mpc_viscosity.json (matched set, periodic forcing)")


def fit_exponent(times, normalized, error, blocks, window, offset):
    """The exponent in ``window`` (:func:`~openmm_mpc.transport.tails.fit_tail`: None with its reason where the
    tail changes sign or the window lies beyond the largest lag) and the spread of the blocks' exponents."""
    fit = fit_tail(times, normalized + offset, error, window)
    block_error = error * np.sqrt(blocks.shape[0])
    per_block = [block_fit.exponent for block_fit in
                 (fit_tail(times, block / block[0] + offset, block_error, window) for block in blocks) if block_fit.ok]
    spread = float(np.std(per_block, ddof=1) / np.sqrt(len(per_block))) if fit.ok and len(per_block) >= 3 else None
    return {"window_ps": list(window), "exponent": fit.exponent, "exponent_error_fit": fit.exponent_error,
            "exponent_error_blocks": spread, "fit_reason": fit.reason, "lags_in_window": fit.n_points}


def main():
    parser = parser_for(__doc__)
    parser.add_argument("--cells", type=int, default=48, help="cube edge in MPC cells (default 48: 33.6 nm)")
    parser.add_argument("--sample-ps", type=float, default=3000.0)
    parser.add_argument("--max-lag-ps", type=float, default=100.0)
    parser.add_argument("--out", default=os.path.join(HERE, "results", "mpc_vacf_large_box.json"))
    parser.add_argument("--figure", default=os.path.join(HERE, "..", "docs", "figures", "mpc_vacf_large_box.png"))
    parser.add_argument("--redraw", action="store_true",
                        help="draw --figure from the stored --out JSON (its curves) and run nothing")
    args = parser.parse_args()
    if args.redraw:
        prepare_outputs(args, args.figure)
        with open(args.out) as stream:
            plot(json.load(stream), args.figure)
        return
    prepare_outputs(args, args.out, args.figure)

    scene = pure_mpc_cube(openmm_mpc.Scene.formula_matched(), args.cells)
    dt = scene.run.time_step  # one collision per step
    model = build_model(scene)
    simulation = model.create_simulation()
    simulation.reporters.append(StepProgress(100 + int(round(args.sample_ps / dt)), "mpc_vacf_large_box"))
    simulation.step(100)  # 30 ps: the start is Maxwellian at T already; let the cell statistics settle
    max_lag = int(round(args.max_lag_ps / dt))
    samples = int(round(args.sample_ps / dt))
    lags = sparse_lags(max_lag)
    vacf = VelocityAutocorrelationReporter(1, max_lag, samples // N_BLOCKS, N_BLOCKS,
                                           start_step=simulation.currentStep, lags=lags)
    simulation.reporters.append(vacf)
    start, chunk = time.perf_counter(), max(1, samples // 30)
    while vacf.n_samples < samples:
        simulation.step(min(chunk, samples - vacf.n_samples))
        print(f"{vacf.n_samples * dt:.0f}/{args.sample_ps:.0f} ps, {time.perf_counter() - start:.0f} s", flush=True)
    wall = time.perf_counter() - start

    times = vacf.lag_times(dt)
    normalized, error = vacf.normalized()
    blocks = vacf.block_vacfs()
    diffusion = vacf.diffusion(dt)
    nu, nu_error, nu_source = matched_viscosity()
    n_particles = scene.n_particles
    offset = 2.0 / (3.0 * n_particles)
    box = scene.box.lengths
    lattice = periodic_box_tail(times[1:], diffusion.value, nu, box, n_particles)
    continuum = continuum_tail(times[1:], diffusion.value, nu, n_particles / np.prod(box))
    fits = [fit_exponent(times, normalized, error, blocks, window, offset) for window in EARLIER_WINDOWS_PS + (FIT_WINDOW_PS,)]
    main_fit = fits[-1]
    if main_fit["lags_in_window"] < 3:
        raise SystemExit(f"the fit window {FIT_WINDOW_PS} ps needs --max-lag-ps above {FIT_WINDOW_PS[1]}; fits: {fits}")
    inside = (times[1:] >= FIT_WINDOW_PS[0]) & (times[1:] <= FIT_WINDOW_PS[1])
    weights = 1 / error[1:][inside] ** 2
    amplitude = float(np.sum(weights * normalized[1:][inside] * lattice[inside]) / np.sum(weights * lattice[inside] ** 2))
    block_amplitudes = [np.sum(weights * (b[1:][inside] / b[0]) * lattice[inside]) / np.sum(weights * lattice[inside] ** 2)
                        for b in blocks]
    result = {"cells_per_edge": args.cells, "box_nm": list(box), "n_particles": n_particles,
              "sampled_ps": vacf.n_samples * dt, "time_origins": vacf.n_samples, "sample_interval_ps": dt,
              "n_blocks": N_BLOCKS, "lags": lags.tolist(), "wall_seconds": wall,
              "D_nm2_per_ps": diffusion.value, "D_error": diffusion.error, "D_integrated_to_ps": args.max_lag_ps,
              "nu_nm2_per_ps": nu, "nu_error": nu_error, "nu_source": nu_source, "k0_offset": offset,
              "fit_window_ps": list(FIT_WINDOW_PS), "fits": fits,
              "exponent": main_fit["exponent"], "fit_reason": main_fit["fit_reason"],
              "exponent_pass": bool(main_fit["exponent"] is not None and abs(main_fit["exponent"] + 1.5) <= 0.2),
              "amplitude_over_periodic_prediction": amplitude,
              "amplitude_error": float(np.std(block_amplitudes, ddof=1) / np.sqrt(len(block_amplitudes))),
              "amplitude_pass": bool(abs(amplitude - 1) <= 0.3),
              "_t": times.tolist(), "_c": normalized.tolist(), "_err": error.tolist(),
              "_lattice": [float("nan")] + lattice.tolist(), "_continuum": [float("nan")] + continuum.tolist()}
    os.makedirs(os.path.dirname(args.out), exist_ok=True)
    with replacing(args.out), open(args.out, "w") as stream:
        json.dump(result, stream, indent=1)
    for fit in fits:
        print(f"window {fit['window_ps']} ps: " + (f"no fit: {fit['fit_reason']}" if fit["exponent"] is None else
              f"exponent {fit['exponent']:.3f} ± {fit['exponent_error_fit']:.3f} (fit), "
              + ("" if fit["exponent_error_blocks"] is None else f"± {fit['exponent_error_blocks']:.3f} (blocks), ")
              + f"{fit['lags_in_window']} lags"))
    print(f"D = {diffusion.value:.5f} ± {diffusion.error:.5f} nm²/ps, ν = {nu:.4f} ({nu_source}); amplitude over "
          f"the lattice prediction in {FIT_WINDOW_PS} ps: {amplitude:.3f} ± {result['amplitude_error']:.3f}; {wall:.0f} s")
    plot(result, args.figure)


def plot(result, path):
    """The figure of :mod:`_vacf_figure` (|C| with its sign marked, and t^{3/2} C on a linear axis) for ``result``."""
    entry = {key: value for key, value in result.items() if not key.startswith("_")}
    entry.update({key[1:]: np.asarray(value, dtype=float) for key, value in result.items() if key.startswith("_")})
    entry.update(system="pure MPC", exponent_error_blocks=result["fits"][-1].get("exponent_error_blocks"))
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    with replacing(path):
        plot_tails([entry], path, f"N = {result['n_particles']:,}, {result['time_origins']:,} time origins, "
                                  f"lags to {result['_t'][-1]:.0f} ps")


if __name__ == "__main__":
    main()
