"""Does sound explain the VACF of pure MPC and of the intermediate identities? (issue 5, docs §7)

The VACF prediction used in vacf_tails.py is the transverse lattice sum, (2/(3N)) Σ_{k≠0}
e^{−(D+ν)k²t}. The longitudinal modes add, per Cartesian component of a cubic box,

    (1/(3N)) Σ_{k≠0} e^{−D k² t} φ_L(k, t),

where φ_L is the normalised autocorrelation of the longitudinal current j_L(k, t) = Σ_i v_i·k̂ e^{ik·r_i}.
This script measures φ_L at the smallest wave vectors of the pure-MPC box of vacf_tails.py (7 nm,
6,981 particles; streamed one MD step per collision), fits the damped-sound form

    φ_L(k, t) = e^{−Γ k² t} [cos(c k t) + (Γ k / c) sin(c k t)]

for the sound speed c and damping Γ, and compares the measured MPC VACF (the curves saved by
vacf_tails.py) with the transverse prediction alone and with both parts, using the D and ν that
vacf_tails.py measured. Writes JSON and a figure.

    python validation/mpc_sound.py   (about 1 minute)
"""

import json
import os

import numpy as np
from openmm import unit
from scipy.optimize import curve_fit

import openmm_mpc
from openmm_mpc import PeriodicBox
from openmm_mpc.model import build_model
from openmm_mpc.run.progress import StepProgress
from openmm_mpc.transport.campaigns.measure import equilibrate_temperature
from openmm_mpc.transport.campaigns.calibration import pure_mpc_cube
from openmm_mpc.transport.tails import periodic_box_tail

from _common import parser_for, replacing, prepare_outputs

HERE = os.path.dirname(os.path.abspath(__file__))


# Where vacf_tails.py left each system's VACF: (results file stem, system name in it).
VACF_RUNS = {"mpc": ("vacf_tails_exponents", "mpc"), "lj": ("vacf_tails_exponents", "lj"),
             "w0.5": ("vacf_tails_w05_long", "w0.5"), "w0.25": ("vacf_tails_exponents_b", "w0.25"),
             "w0.75": ("vacf_tails_exponents_b", "w0.75")}


def current_samples(system, samples, harmonics, box_length=7.0):
    """Transverse and longitudinal currents of ``system`` (as in vacf_tails.py) in a cubic box: pure MPC
    streamed one step per collision and sampled at every collision, the others sampled every 0.1 ps."""
    from vacf_tails import SYSTEMS

    scene = openmm_mpc.Scene.formula_matched()
    if system == "mpc":
        fast = pure_mpc_cube(scene, int(round(box_length / scene.collision.cell_size)))
        stride, equilibration = 1, 50
    else:
        fast = scene.replace(box=PeriodicBox(box_length, box_length, box_length), identity=SYSTEMS[system])
        stride, equilibration = 10, 2000
    model = build_model(fast)
    simulation = model.create_simulation()
    simulation.reporters.append(StepProgress(equilibration + samples * stride, f"mpc_sound {system}"))
    if model.fully_atomistic:
        equilibrate_temperature(model, simulation, equilibration)  # NVE: rescale to T first, as vacf_tails.py
    else:
        simulation.step(equilibration)
    length = fast.box.lengths[0]

    # For k along axis a: the longitudinal current uses v_a, the two transverse ones the other components.
    longitudinal = np.empty((samples, len(harmonics), 3), dtype=complex)
    transverse = np.empty((samples, len(harmonics), 6), dtype=complex)
    others = ((1, 2), (0, 2), (0, 1))
    for step in range(samples):
        state = simulation.context.getState(getPositions=True, getVelocities=True)
        positions = state.getPositions(asNumpy=True).value_in_unit(unit.nanometer)
        velocities = state.getVelocities(asNumpy=True).value_in_unit(unit.nanometer / unit.picosecond)
        for row, m in enumerate(harmonics):
            phases = np.exp(1j * (2 * np.pi * m / length) * positions)  # (N, 3): k along x, y, z
            projected = velocities.T @ phases  # [component, axis]
            longitudinal[step, row] = np.diag(projected)
            transverse[step, row] = [projected[b, a] for a in range(3) for b in others[a]]
        simulation.step(stride)
    return longitudinal, transverse, stride * fast.run.time_step, length, fast.n_particles


def autocorrelation(series, max_lag):
    """Normalised autocorrelation of a complex series over all origins (FFT), averaged over columns."""
    n = series.shape[0]
    padded = np.fft.fft(series - series.mean(0), n=2 * n, axis=0)
    correlation = np.fft.ifft(padded * np.conj(padded), axis=0)[:max_lag].real / (n - np.arange(max_lag))[:, None]
    return (correlation / correlation[0]).mean(axis=1)


def damped_sound(t, speed, damping, k):
    return np.exp(-damping * k**2 * t) * (np.cos(speed * k * t) + damping * k / speed * np.sin(speed * k * t))


def longitudinal_sum(times, diffusion, speed, damping, length, n_particles, m_max=12):
    """(1/(3N)) Σ_{k≠0} e^{−Dk²t} φ_L(k, t) over the cubic lattice up to |m_i| ≤ m_max."""
    m = np.arange(-m_max, m_max + 1)
    mx, my, mz = np.meshgrid(m, m, m, indexing="ij")
    k = 2 * np.pi / length * np.sqrt(mx**2 + my**2 + mz**2).ravel()
    k = k[k > 0]
    values, counts = np.unique(np.round(k, 12), return_counts=True)
    total = np.zeros_like(times)
    for kk, count in zip(values, counts):
        total += count * np.exp(-diffusion * kk**2 * times) * damped_sound(times, speed, damping, kk)
    return total / (3.0 * n_particles)


def measured_mode_sum(times, lags, k_grid, phi_transverse, phi_longitudinal, diffusion, length, n_particles,
                      m_max=12):
    """(1/N) Σ_{k≠0} e^{−Dk²t} [(2/3) φ_T(|k|, t) + (1/3) φ_L(|k|, t)] with the measured φ's,
    linear in |k| between the measured wave numbers and zero beyond the largest one; returns the
    transverse and the longitudinal part."""
    m = np.arange(-m_max, m_max + 1)
    mx, my, mz = np.meshgrid(m, m, m, indexing="ij")
    k = 2 * np.pi / length * np.sqrt(mx**2 + my**2 + mz**2).ravel()
    k = k[(k > 0) & (k <= k_grid[-1] + 1e-9)]
    values, counts = np.unique(np.round(k, 12), return_counts=True)
    parts = np.zeros((2, times.size))
    for kk, count in zip(values, counts):
        for row, (phi, weight) in enumerate(((phi_transverse, 2.0 / 3.0), (phi_longitudinal, 1.0 / 3.0))):
            at_k = np.array([np.interp(kk, k_grid, phi[:, lag]) for lag in range(phi.shape[1])])
            parts[row] += count * weight * np.exp(-diffusion * kk**2 * times) * np.interp(times, lags, at_k)
    return parts / n_particles


def main():
    parser = parser_for(__doc__)
    parser.add_argument("--system", default="mpc", choices=list(VACF_RUNS))
    parser.add_argument("--samples", type=int, default=4000,
                        help="current samples (pure MPC: one per 0.3 ps collision; others: one per 0.1 ps)")
    parser.add_argument("--out", help="default validation/results/mpc_sound.json (mpc) or mode_sum_{system}.json")
    parser.add_argument("--figure", help="default docs/figures/mpc_sound.png (mpc) or mode_sum_{system}.png")
    args = parser.parse_args()
    stem = "mpc_sound" if args.system == "mpc" else f"mode_sum_{args.system}"
    args.out = args.out or os.path.join(HERE, "results", f"{stem}.json")
    args.figure = args.figure or os.path.join(HERE, "..", "docs", "figures", f"{stem}.png")
    prepare_outputs(args, args.out, args.figure)
    harmonics = tuple(range(1, 11))
    currents, transverse_currents, dt, length, n_particles = current_samples(args.system, args.samples, harmonics)
    max_lag = int(round(60.0 / dt))
    lags = np.arange(max_lag) * dt
    k_grid = 2 * np.pi * np.array(harmonics) / length
    phi_longitudinal = np.array([autocorrelation(currents[:, row, :], max_lag) for row in range(len(harmonics))])
    phi_transverse = np.array([autocorrelation(transverse_currents[:, row, :], max_lag)
                               for row in range(len(harmonics))])
    fits = []
    for row, m in enumerate(harmonics[:2]):
        k = 2 * np.pi * m / length
        phi = phi_longitudinal[row]
        (speed, damping), _ = curve_fit(lambda t, c, g: damped_sound(t, c, g, k), lags, phi, p0=(0.2, 0.1),
                                        bounds=([0.01, 0.0], [5.0, 5.0]))
        fits.append({"harmonic": m, "k_per_nm": k, "sound_speed_nm_per_ps": float(speed),
                     "damping_nm2_per_ps": float(damping), "phi": phi.tolist()})
        print(f"k = {k:.3f} /nm: c = {speed:.4f} nm/ps, Gamma = {damping:.4f} nm^2/ps", flush=True)
    speed, damping = fits[0]["sound_speed_nm_per_ps"], fits[0]["damping_nm2_per_ps"]

    run, name = VACF_RUNS[args.system]
    curves = np.load(os.path.join(HERE, "results", f"{run}_curves.npz"))
    with open(os.path.join(HERE, "results", f"{run}.json")) as stream:
        rows = json.load(stream)
        row = next(item for item in (rows if isinstance(rows, list) else [rows]) if item["system"] == name)
    times, measured, error = curves[f"{name}_t"][1:], curves[f"{name}_c"][1:], curves[f"{name}_err"][1:]
    diffusion, nu = row["D_nm2_per_ps"], row["nu_nm2_per_ps"]
    transverse = periodic_box_tail(times, diffusion, nu, [length] * 3, n_particles)
    longitudinal = longitudinal_sum(times, diffusion, speed, damping, length, n_particles)
    mode_transverse, mode_longitudinal = measured_mode_sum(times, lags, k_grid, phi_transverse, phi_longitudinal,
                                                           diffusion, length, n_particles)
    mode_sum = mode_transverse + mode_longitudinal
    window = (times >= 1.0) & (times <= 12.0)

    def chi2(prediction):
        return float(np.mean(((measured - prediction) / error)[window] ** 2))

    result = {"system": args.system, "current_samples": args.samples, "sample_interval_ps": dt, "sound": [{key: value for key, value in fit.items() if key != "phi"} for fit in fits],
              "isothermal_sound_speed_nm_per_ps": float(np.sqrt(openmm_mpc._units.BOLTZMANN * 150.0 / 39.948)),
              "D_nm2_per_ps": diffusion, "nu_nm2_per_ps": nu,
              "reduced_chi2_1_to_12_ps": {"transverse_only": chi2(transverse),
                                          "transverse_plus_longitudinal": chi2(transverse + longitudinal),
                                          "measured_mode_sum": chi2(mode_sum)},
              "mode_sum_k_max_per_nm": float(k_grid[-1]),
              "at_ps": {str(t): {"measured": float(np.interp(t, times, measured)),
                                 "transverse": float(np.interp(t, times, transverse)),
                                 "with_longitudinal": float(np.interp(t, times, transverse + longitudinal)),
                                 "measured_mode_sum": float(np.interp(t, times, mode_sum)),
                                 "its_transverse_part": float(np.interp(t, times, mode_transverse)),
                                 "its_longitudinal_part": float(np.interp(t, times, mode_longitudinal))}
                        for t in (2.0, 4.0, 6.0, 8.0, 10.0)}}
    with replacing(args.out), open(args.out, "w") as stream:
        json.dump(result, stream, indent=1)
    print(json.dumps({key: value for key, value in result.items()}, indent=1))

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, axes = plt.subplots(1, 2, figsize=(11, 4))
    for fit in fits:
        k = fit["k_per_nm"]
        axes[0].plot(lags, fit["phi"], ".", ms=2, label=f"measured, k = {k:.2f}/nm")
        axes[0].plot(lags, damped_sound(lags, fit["sound_speed_nm_per_ps"], fit["damping_nm2_per_ps"], k), lw=0.8,
                     label=f"fit: c = {fit['sound_speed_nm_per_ps']:.3f} nm/ps, Γ = {fit['damping_nm2_per_ps']:.3f}")
    axes[0].set_xlabel("t (ps)"), axes[0].set_ylabel("longitudinal current ACF"), axes[0].legend(fontsize=7)
    axes[1].errorbar(times, measured, yerr=error, fmt=".", ms=2, lw=0.5, label=f"{args.system} VACF (vacf_tails.py)")
    axes[1].plot(times, transverse, label="transverse lattice sum")
    axes[1].plot(times, transverse + longitudinal, label="+ longitudinal (measured c, Γ)")
    axes[1].plot(times, mode_sum, label="mode sum with the measured φ_T(k, t), φ_L(k, t)")
    axes[1].axhline(0, color="0.5", lw=0.5)
    axes[1].set_xlim(0, 15), axes[1].set_ylim(-0.002, 0.01)
    axes[1].set_xlabel("t (ps)"), axes[1].set_ylabel("VACF / VACF(0)"), axes[1].legend(fontsize=7)
    figure.tight_layout()
    with replacing(args.figure):
        figure.savefig(args.figure, dpi=110)


if __name__ == "__main__":
    main()
