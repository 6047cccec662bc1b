"""Does the box's sound flatten the random walk's VACF tail? (issue 14, item 5; docs/validation.md §7c)

A diagnostic after the runs, not a change of their analysis: the exponent of §7c stays the one
fitted to C + 2/(3N) in the window fixed before the runs. Here the sound speed c and damping Γ of
the same fluid (the default scene, every particle's w random-walking, 27 thermostat passes) are
measured from the longitudinal current j_L(k, t) = Σ_i v_i·k̂ e^{ik·r_i} at the two smallest wave
numbers of a smaller cube (``--box``, a whole number of the default's cells), fitted with the
damped-sound form φ_L(k, t) = e^{−Γk²t} [cos ckt + (Γk/c) sin ckt] (validation/mpc_sound.py). The
VACF of the 13.904 nm box is then modelled as the transverse lattice sum (the runs' D, the
periodic-forcing ν) plus the longitudinal one,

    C(t)/C(0) = (2/(3N)) Σ_{k≠0} e^{−(D+ν)k²t} + (1/(3N)) Σ_{k≠0} e^{−Dk²t} φ_L(k, t),

and the model's exponent of C + 2/(3N) is fitted in the runs' window, for that box and for larger
ones, beside the transverse part's alone (−1.500 there). The model is compared with the pooled
measured VACF (reduced χ² over the window).

    cd validation && python random_walk_sound.py --pooled results/vacf_tails_random_walk_default_pooled.json
    (about 3 minutes on one thread for 300 ps of a 6.95 nm cube)
"""

import json
import os
import time

import numpy as np
from openmm import unit
from scipy.optimize import curve_fit

import openmm_mpc
from openmm_mpc.run.progress import StepProgress
from openmm_mpc.transport.tails import periodic_box_tail

from _common import parser_for, prepare_outputs, replacing
from mpc_sound import autocorrelation, damped_sound, longitudinal_sum
from vacf_tails import system_scene

HERE = os.path.dirname(os.path.abspath(__file__))
BOXES_NM = (13.904, 20.856, 27.808)  # the runs' 22 cells, 33 and 44


def sound_of_random_walk(box_length, samples, passes, seed, threads):
    """c and Γ (nm/ps, nm²/ps) fitted at the cube's two smallest wave numbers, with the φ_L's."""
    scene = system_scene("random_walk", box_length, passes, threads, seed, scene_name="default")
    model = openmm_mpc.build_model(scene)
    simulation = model.create_simulation()
    stride, equilibration = 10, 1000  # a sample every 0.1 ps after 10 ps
    simulation.reporters.append(StepProgress(equilibration + samples * stride, "random_walk_sound"))
    simulation.step(equilibration)
    harmonics = (1, 2)
    currents = np.empty((samples, len(harmonics), 3), dtype=complex)  # k along x, y, z: v_x, v_y, v_z
    for sample in range(samples):
        state = simulation.context.getState(getPositions=True, getVelocities=True)
        positions = state.getPositions(asNumpy=True).value_in_unit(unit.nanometer)
        velocities = state.getVelocities(asNumpy=True).value_in_unit(unit.nanometer / unit.picosecond)
        for row, m in enumerate(harmonics):
            currents[sample, row] = np.einsum("na,na->a", velocities, np.exp(2j * np.pi * m / box_length * positions))
        simulation.step(stride)
    dt = stride * scene.run.time_step
    lags = np.arange(int(round(30.0 / dt))) * dt
    fits = []
    for row, m in enumerate(harmonics):
        k = 2 * np.pi * m / box_length
        phi = autocorrelation(currents[:, row, :], lags.size)
        (speed, damping), covariance = curve_fit(lambda t, c, g: damped_sound(t, c, g, k), lags, phi, p0=(0.5, 0.2),
                                                 bounds=([0.01, 0.0], [5.0, 5.0]))
        fits.append({"harmonic": m, "k_per_nm": k, "sound_speed_nm_per_ps": float(speed),
                     "damping_nm2_per_ps": float(damping), "errors": np.sqrt(np.diag(covariance)).tolist(),
                     "phi": phi.tolist()})
        print(f"k = {k:.3f} /nm: c = {speed:.4f} nm/ps, Gamma = {damping:.4f} nm^2/ps", flush=True)
    return fits, lags, scene.state.number_density


def model_exponent(times, curve, n_particles, window):
    """The exponent of curve + 2/(3N) fitted log–log in ``window`` (ps); None where it is not positive."""
    inside = (times >= window[0] - 1e-9) & (times <= window[1] + 1e-9)
    shifted = curve[inside] + 2.0 / (3.0 * n_particles)
    if np.any(shifted <= 0):
        return None
    return float(np.polyfit(np.log(times[inside]), np.log(shifted), 1)[0])


def main():
    parser = parser_for(__doc__)
    parser.add_argument("--pooled", required=True, help="the pooled JSON of pool_vacf_tails.py (D, ν, window, N)")
    parser.add_argument("--box", type=float, default=6.952, help="the cube the sound is measured in, nm (11 cells)")
    parser.add_argument("--samples", type=int, default=3000, help="current samples, one per 0.1 ps (default 3000)")
    parser.add_argument("--thermostat-passes", type=int, default=27)
    parser.add_argument("--seed", type=int, default=3200)
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--out", default=os.path.join(HERE, "results", "random_walk_sound.json"))
    parser.add_argument("--figure", default=os.path.join(HERE, "..", "docs", "figures", "random_walk_sound.png"))
    args = parser.parse_args()
    if args.samples < 400:
        raise SystemExit(f"--samples: at least 400 (40 ps) for 30 ps of lags, got {args.samples}")
    prepare_outputs(args, args.out, args.figure)
    with open(args.pooled) as stream:
        pooled = json.load(stream)
    pooled = pooled[0] if isinstance(pooled, list) else pooled
    curves = np.load(os.path.splitext(args.pooled)[0] + "_curves.npz")
    started = time.perf_counter()
    fits, lags, density = sound_of_random_walk(args.box, args.samples, args.thermostat_passes, args.seed, args.threads)
    wall = time.perf_counter() - started
    speed, damping = fits[0]["sound_speed_nm_per_ps"], fits[0]["damping_nm2_per_ps"]
    diffusion, nu, window = pooled["D_nm2_per_ps"], pooled["nu_nm2_per_ps"], pooled["fit_window_ps"]
    times = curves["random_walk_t"][1:]
    measured, error = curves["random_walk_c"][1:], curves["random_walk_err"][1:]
    boxes = {}
    for length in BOXES_NM:
        n = int(round(density * length**3))
        transverse = periodic_box_tail(times, diffusion, nu, [length] * 3, n)
        longitudinal = longitudinal_sum(times, diffusion, speed, damping, length, n, m_max=24)
        boxes[f"{length:g}"] = {"n_particles": n, "exponent_transverse": model_exponent(times, transverse, n, window),
                                "exponent_with_sound": model_exponent(times, transverse + longitudinal, n, window),
                                "transverse": transverse, "with_sound": transverse + longitudinal}
    runs_box = boxes[f"{BOXES_NM[0]:g}"]
    inside = (times >= window[0]) & (times <= window[1])

    def chi2(model):
        return float(np.mean(((measured - model) / error)[inside] ** 2))

    result = {"sound_box_nm": args.box, "samples": args.samples, "wall_s": wall, "seed": args.seed,
              "sound": [{key: value for key, value in fit.items() if key != "phi"} for fit in fits],
              "D_nm2_per_ps": diffusion, "nu_nm2_per_ps": nu, "fit_window_ps": window,
              "measured_exponent": pooled["exponent"], "measured_exponent_error": pooled.get("exponent_error_blocks"),
              "reduced_chi2_in_window": {"transverse_only": chi2(runs_box["transverse"]),
                                         "with_sound": chi2(runs_box["with_sound"])},
              "model_exponents": {box: {key: value for key, value in entry.items() if key.startswith(("exp", "n_"))}
                                  for box, entry in boxes.items()}}
    with replacing(args.out), open(args.out, "w") as stream:
        json.dump(result, stream, indent=1)
    print(json.dumps(result, indent=1))
    plot(fits, lags, times, measured, error, boxes, window, args.figure)


def plot(fits, lags, times, measured, error, boxes, window, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, (left, right) = plt.subplots(1, 2, figsize=(11, 4.2))
    for fit in fits:
        k = fit["k_per_nm"]
        left.plot(lags, fit["phi"], ".", ms=2, label=f"measured, k = {k:.2f}/nm")
        left.plot(lags, damped_sound(lags, fit["sound_speed_nm_per_ps"], fit["damping_nm2_per_ps"], k), lw=0.8,
                  label=f"fit: c = {fit['sound_speed_nm_per_ps']:.3f} nm/ps, Γ = {fit['damping_nm2_per_ps']:.3f} nm²/ps")
    left.set_xlabel("t (ps)"), left.set_ylabel("longitudinal current autocorrelation φ_L(k, t)")
    left.legend(fontsize=7)
    scale = times**1.5
    right.errorbar(times, scale * measured, yerr=scale * error, fmt=".", ms=2, lw=0.4, color="k",
                   label="measured, pooled runs (13.9 nm)")
    for (box, entry), color in zip(boxes.items(), ("C0", "C1", "C2")):
        right.plot(times, scale * entry["transverse"], ls="--", color=color, lw=0.8, label=f"{box} nm: transverse only")
        exponent = entry["exponent_with_sound"]
        right.plot(times, scale * entry["with_sound"], color=color, label=f"{box} nm: with sound (" + (
            f"exponent {exponent:.2f})" if exponent is not None else "not positive in the window)"))
    right.axvspan(*window, color="0.9")
    right.set_xlim(0, 25), right.set_ylim(-0.004, 0.012)
    right.set_xlabel("t (ps)"), right.set_ylabel("t^{3/2} C(t)/C(0) (ps^{3/2})"), right.legend(fontsize=6)
    figure.tight_layout()
    with replacing(path):
        figure.savefig(path, dpi=110)


if __name__ == "__main__":
    main()
