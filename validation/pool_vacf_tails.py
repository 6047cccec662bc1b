"""Pool independent vacf_tails.py runs of one system into one VACF, its exponent and its amplitude.

The runs must agree in system, scene, box, particle number, thermostat passes, fit window and
lags (all read from their JSONs, which ``vacf_tails.py`` writes with the block VACFs in the
``*_curves.npz`` beside each). The analysis is fixed here, before the runs it is used on:

- **Pooled C(t)/C(0)**: the mean of all runs' normalised blocks, each block weighted by its length
  in ps; the error per lag is the standard error of that weighted mean over the blocks.
- **Exponent**: :func:`openmm_mpc.transport.tails.fit_tail` of the pooled C + 2/(3N) (the k = 0
  term a box with conserved momentum lacks) in the runs' own fit window, or in ``--fit-window``
  where a later window was fixed after the runs were made (the runs must then agree in everything
  but their own window, and the new one must lie within their lags). Its quoted error is the
  jackknife over runs (leave one run out, refit), which carries the run-to-run scatter that block
  errors within a run miss; the fit's own error is reported beside it.
- **Amplitude**: the pooled C against the periodic-box transverse-mode tail
  (:func:`~openmm_mpc.transport.tails.periodic_box_tail`) from the fluid's own D (the runs'
  time-weighted mean) and ν: the periodic-forcing ν of ``--nu-json`` (a
  ``random_walk_viscosity.py`` result) when given, otherwise the runs' transverse-current ν
  weighted by their errors. A weighted least-squares ratio in the window; jackknife error.
- **Criteria** (issue 14, item 5): exponent within −1.5 ± 0.15, amplitude within 20% of 1.

    python validation/pool_vacf_tails.py results/vacf_tails_random_walk_default_box13.9_seed*.json \\
        --nu-json results/random_walk_viscosity_random_walk_default_passes27.json \\
        --out results/vacf_tails_random_walk_default_pooled.json \\
        --figure ../docs/figures/vacf_tails_random_walk_default_pooled.png          (seconds)
"""

import json
import os

import numpy as np

from openmm_mpc.transport.tails import continuum_tail, fit_tail, periodic_box_tail

from _common import parser_for, prepare_outputs, replacing
from _vacf_figure import plot_tails

#: JSON fields that must be equal across pooled runs.
MATCHED = ("system", "scene", "box_nm", "n_particles", "fit_window_ps", "sample_interval_ps", "collision")
EXPONENT_TOLERANCE = 0.15
AMPLITUDE_TOLERANCE = 0.20


def load_run(path):
    """A run's JSON record (its first system) with its ``t`` and normalised ``blocks`` arrays."""
    with open(path) as stream:
        records = json.load(stream)
    if len(records) != 1:
        raise ValueError(f"runs: {path} holds {len(records)} systems; pool runs of one system each")
    record = dict(records[0])
    curves = np.load(os.path.splitext(path)[0] + "_curves.npz")
    name = record["system"]
    if f"{name}_blocks" not in curves:
        raise ValueError(f"runs: {path} has no block VACFs in its curves file (made before they were stored)")
    record["t"] = np.asarray(curves[f"{name}_t"], dtype=float)
    record["blocks"] = np.asarray(curves[f"{name}_blocks"], dtype=float)
    record["block_ps"] = record["sampled_ps"] / record["n_blocks"]
    record["source"] = os.path.basename(path)
    return record


def pooled_curve(runs):
    """(C, standard error) over all blocks of ``runs``, blocks weighted by their length."""
    blocks = np.concatenate([run["blocks"] for run in runs])
    weights = np.concatenate([np.full(len(run["blocks"]), run["block_ps"]) for run in runs])
    weights = weights / weights.sum()
    mean = weights @ blocks
    variance = (weights @ (blocks - mean) ** 2) / (1 - np.sum(weights**2))  # unbiased weighted variance
    return mean, np.sqrt(variance * np.sum(weights**2))


def fluid_transport(runs, nu_json=None):
    """(D, ν, where ν came from) for the amplitude's prediction."""
    durations = np.array([run["sampled_ps"] for run in runs])
    diffusion = float(durations @ [run["D_nm2_per_ps"] for run in runs] / durations.sum())
    if nu_json is not None:
        with open(nu_json) as stream:
            forced = json.load(stream)
        return diffusion, float(forced["nu_nm2_per_ps"]), f"periodic forcing ({os.path.basename(nu_json)})"
    nu = np.array([run["nu_nm2_per_ps"] for run in runs])
    weights = np.array([run["nu_error"] for run in runs]) ** -2.0
    return diffusion, float(weights @ nu / weights.sum()), "transverse current of the runs"


def k0_offset(run):
    """2/(3N): the k = 0 term of the VACF that a box with conserved momentum lacks."""
    return 2.0 / (3.0 * run["n_particles"])


def analyse(runs, diffusion, nu, window):
    """Exponent and amplitude of the pooled curve of ``runs`` in ``window`` (ps; see the module docstring)."""
    first = runs[0]
    times = first["t"]
    offset = k0_offset(first)
    curve, error = pooled_curve(runs)
    fit = fit_tail(times, curve + offset, error, window)
    inside = (times >= window[0]) & (times <= window[1])
    lattice = periodic_box_tail(times[1:], diffusion, nu, first["box_nm"], first["n_particles"])
    predicted = lattice[inside[1:]]
    weights = error[inside] ** -2.0
    amplitude = float(np.sum(weights * curve[inside] * predicted) / np.sum(weights * predicted**2))
    return fit, amplitude, curve, error, lattice


def own_fit(run, window):
    """The fit of one run's own blocks in ``window`` (its error from those blocks)."""
    curve, error = pooled_curve([run])
    return fit_tail(run["t"], curve + k0_offset(run), error, window)


def jackknife(values):
    """Jackknife standard error of leave-one-out estimates ``values``."""
    values = np.asarray(values, dtype=float)
    n = len(values)
    return float(np.sqrt((n - 1) / n * np.sum((values - values.mean()) ** 2)))


def main():
    parser = parser_for(__doc__, progress=False)
    parser.add_argument("runs", nargs="+", metavar="RUN.json", help="vacf_tails.py results, one system each")
    parser.add_argument("--nu-json", default=None, help="random_walk_viscosity.py result whose ν sets the prediction")
    parser.add_argument("--out", required=True, help="the pooled result (JSON; its curves beside it as *_curves.npz)")
    parser.add_argument("--figure", required=True, help="the pooled VACF figure (PNG)")
    parser.add_argument("--fit-window", type=float, nargs=2, default=None, metavar=("START", "END"),
                        help="fit in this window (ps) instead of the runs' own; default: theirs")
    args = parser.parse_args()
    if len(args.runs) < 3:
        raise SystemExit(f"runs: need at least 3 runs for a jackknife error, got {len(args.runs)}")
    try:
        runs = [load_run(path) for path in args.runs]
    except (OSError, ValueError, KeyError) as error:
        raise SystemExit(str(error)) from None
    for key in MATCHED:
        if key == "fit_window_ps" and args.fit_window is not None:
            continue
        if any(run.get(key) != runs[0].get(key) for run in runs):
            raise SystemExit(f"runs: they differ in {key}; pool only runs of one set-up")
    if any(not np.array_equal(run["t"], runs[0]["t"]) for run in runs):
        raise SystemExit("runs: they differ in their lags (--max-lag-ps); pool only runs of one set-up")
    window = tuple(runs[0]["fit_window_ps"]) if args.fit_window is None else tuple(args.fit_window)
    if args.fit_window is not None and not 0 < window[0] < window[1] <= runs[0]["t"][-1] + 1e-9:
        raise SystemExit(f"--fit-window: START and END must satisfy 0 < START < END <= the runs' longest lag "
                         f"({runs[0]['t'][-1]:g} ps), got {window[0]:g} {window[1]:g}")
    curves = os.path.splitext(args.out)[0] + "_curves.npz"
    prepare_outputs(args, args.out, args.figure, curves)
    diffusion, nu, nu_source = fluid_transport(runs, args.nu_json)
    fit, amplitude, curve, error, lattice = analyse(runs, diffusion, nu, window)
    if not fit.ok:
        raise SystemExit(f"pooled VACF: {fit.label()}")
    leave_one_out = [analyse(runs[:i] + runs[i + 1:], diffusion, nu, window) for i in range(len(runs))]
    exponents = [item[0].exponent for item in leave_one_out if item[0].ok]
    first = runs[0]
    exponent_error = jackknife(exponents) if len(exponents) == len(runs) else None
    amplitude_error = jackknife([item[1] for item in leave_one_out])
    temperatures = [run["temperature_K"] for run in runs]
    result = {"system": first["system"], "scene": first["scene"], "box_nm": first["box_nm"],
              "n_particles": first["n_particles"], "runs": [run["source"] for run in runs],
              "seeds": [run["seed"] for run in runs], "sampled_ps": float(sum(run["sampled_ps"] for run in runs)),
              "n_blocks": int(sum(len(run["blocks"]) for run in runs)),
              "temperature_K": float(np.mean(temperatures)), "temperature_range_K": [min(temperatures), max(temperatures)],
              "D_nm2_per_ps": diffusion, "nu_nm2_per_ps": nu, "nu_source": nu_source, "k0_offset": k0_offset(first),
              **fit.to_json(), "exponent_error_blocks": exponent_error, "exponent_error_kind": "jackknife over runs",
              "amplitude_over_periodic_prediction": amplitude, "amplitude_error": amplitude_error,
              "exponent_pass": bool(exponent_error is not None and abs(fit.exponent + 1.5) <= EXPONENT_TOLERANCE),
              "amplitude_pass": bool(abs(amplitude - 1) <= AMPLITUDE_TOLERANCE),
              "per_run_exponents": [run.get("exponent") for run in runs],
              "per_run_exponents_in_window": [own_fit(run, window).to_json() for run in runs],
              "runs_fit_windows_ps": sorted({tuple(run["fit_window_ps"]) for run in runs})}
    times = first["t"]
    density = first["n_particles"] / np.prod(first["box_nm"])
    continuum = np.concatenate([[np.nan], continuum_tail(times[1:], diffusion, nu, density)])
    arrays = {"t": times, "c": curve, "err": error, "continuum": continuum, "lattice": np.concatenate([[np.nan], lattice])}
    with replacing(curves):
        np.savez(curves, **{f"{first['system']}_{key}": value for key, value in arrays.items()})
    with replacing(args.out), open(args.out, "w") as stream:
        json.dump([result], stream, indent=2)
    entry = {**result, **arrays}
    with replacing(args.figure):
        plot_tails([entry], args.figure, f"{len(runs)} runs pooled; ν: {nu_source.split(' (')[0]}")
    print(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
