"""The D–η plane: both fluids' measured transport against the seed's targets, from stored results (docs §2, §1).

Reads only what earlier runs stored in validation/results (nothing is simulated, no number is
typed in here) and draws, in the plane of the self-diffusion coefficient D and the shear
viscosity η:

- the targets D = 0.0056 nm²/ps, η = 1.74e-4 Pa s (``transport.matching``) with the issue's ±3% box;
- the LJ fluid measured (Green–Kubo η, D from the VACF plus the Yeh–Hummer term), with error bars:
  at the default state point (``lj_transport.json``) and at the triple point
  (``lj_transport_triple_point.json``, the estimator's check against the literature, not a
  candidate state point); and at each point of the state-point search (``lj_transport_rho*_T*.json``,
  docs/validation.md §2d), error bars the standard error over its independent runs;
- the MPC fluid: each parameter set's SRD-formula point (open) joined to its measured point
  (filled): η by periodic forcing (``mpc_viscosity.json``, precise) or by the transverse current
  (``mpc_calibration.json``, ±10–20%), D measured with the Yeh–Hummer term; the default scene's set
  is starred.

η = ρ_m ν with ρ_m = n m of each set (n = M/a³ where the cell is stored, else the default scene's).
A file that is missing is skipped with a line saying so.

    python validation/d_eta_plane.py   (seconds) → docs/figures/d_eta_plane.png
"""

import glob
import json
import os

import numpy as np

import openmm_mpc
from openmm_mpc._units import PASCAL_SECOND_PER_MD_VISCOSITY as PA_S
from openmm_mpc.run.output import log
from openmm_mpc.transport.matching import SEED_DIFFUSION, SEED_VISCOSITY_PA_S

from _common import parser_for, prepare_outputs, replacing

HERE = os.path.dirname(os.path.abspath(__file__))
RESULTS = os.path.join(HERE, "results")
TOLERANCE = 0.03  # the "within 3%" of each target
LJ_COLORS = ("C0", "C1", "C4", "C5", "C6", "C7", "C8", "C9")  # C2 and C3 are the MPC measurements'


def _load(name):
    path = os.path.join(RESULTS, name)
    if not os.path.exists(path):
        log(f"{name}: not found, skipped")
        return None
    with open(path) as stream:
        return json.load(stream)


def lj_points():
    """[(label, D, D error, η Pa s, η error)] of the stored LJ runs."""
    points = []
    default = _load("lj_transport.json")
    if default is not None:
        # D error: the VACF's and the Yeh–Hummer term's, which scales as 1/η.
        correction = default["yeh_hummer_correction_nm2_per_ps"]
        d_error = np.hypot(default["D_vacf_error"], correction * default["eta_error_Pa_s"] / default["eta_Pa_s"])
        points.append((f"LJ, default state (ρ* = 0.8, 150 K; N = {default['n_particles']:,}, "
                       f"{default['frames'] * default['frame_time_ps'] / 1000:g} ns)", default["D_corrected_nm2_per_ps"],
                       d_error, default["eta_Pa_s"], default["eta_error_Pa_s"]))
    triple = _load("lj_transport_triple_point.json")
    if triple is not None:
        points.append((f"LJ, triple point (T* = {triple['reduced']['T']:.3f}, ρ* = {triple['reduced']['rho']:.4f}; "
                       f"{len(triple['runs'])} runs): estimator check, not a candidate",
                       triple["D_corrected_nm2_per_ps"], triple["D_corrected_error"], triple["eta_Pa_s"],
                       triple["eta_error_Pa_s"]))
    for name in sorted(glob.glob(os.path.join(RESULTS, "lj_transport_rho*_T*.json"))):  # the state-point search
        with open(name) as stream:
            point = json.load(stream)
        points.append((f"LJ, ρ* = {point['reduced']['rho']:.3f}, T* = {point['reduced']['T']:.3f} "
                       f"({len(point['runs'])} runs, N = {point['n_particles']:,})", point["D_corrected_nm2_per_ps"],
                       point["D_corrected_error"], point["eta_Pa_s"], point["eta_error_Pa_s"]))
    return points


def mpc_points(mass_density, mass):
    """[(label, analytic (D, η), measured (D, D err, η, η err), method, is the default set)] of the stored MPC sets."""
    scene = openmm_mpc.Scene.default()
    default, step = scene.collision, scene.run.time_step
    points = []
    forced = _load("mpc_viscosity.json") or []
    for entry in forced:
        if not 0.5 < entry["D_analytic"] / SEED_DIFFUSION < 2.0:
            log(f"mpc_viscosity.json: set {entry['set']} (D = {entry['D_analytic']:.4f} nm²/ps by the formulas) is not "
                "a candidate for the targets, left out")
            continue
        rho = entry["particles_per_cell"] / entry["cell_size_nm"] ** 3 * mass
        values = np.array([v["nu_nm2_per_ps"] for v in entry["viscosity"]])
        weights = np.array([v["nu_error"] ** -2 for v in entry["viscosity"]])
        nu, nu_error = float(np.sum(weights * values) / weights.sum()), float(weights.sum() ** -0.5)
        is_default = (np.isclose(entry["cell_size_nm"], default.cell_size)
                      and np.isclose(entry["collision_time_ps"], default.collision_interval * step)
                      and np.isclose(np.radians(entry["rotation_angle_deg"]), default.rotation_angle, atol=1e-3))
        points.append((f"MPC {entry['set']} (M = {entry['particles_per_cell']:.1f}, Δt = {entry['collision_time_ps']:g} ps, "
                       f"α = {entry['rotation_angle_deg']:.1f}°)",
                       (entry["D_analytic"], entry["nu_analytic"] * rho * PA_S),
                       (entry["D_measured"], entry["D_measured_error"], nu * rho * PA_S, nu_error * rho * PA_S),
                       "periodic forcing", bool(is_default)))
    calibration = _load("mpc_calibration.json")
    if calibration is not None:
        rows = calibration["scan"] + calibration["calibration_from_default"]["iterations"][1:]
        for row in rows:
            if "D_measured_nm2_per_ps" not in row or "nu_measured_nm2_per_ps" not in row:
                continue  # a scan point with no analytic match was not run
            points.append((f"MPC M = {row['particles_per_cell']:.0f}, {row['collision_interval_steps']} steps, "
                           f"α = {row['rotation_angle_deg']:.1f}°",
                           (row["D_nm2_per_ps"], row["eta_Pa_s"]),
                           (row["D_measured_nm2_per_ps"], row["D_measured_error"],
                            row["nu_measured_nm2_per_ps"] * mass_density * PA_S,
                            row["nu_measured_error"] * mass_density * PA_S),
                           "transverse current", False))
    return points


def draw(axis, lj, mpc, zoom):
    target_d, target_eta = SEED_DIFFUSION, SEED_VISCOSITY_PA_S * 1e4
    axis.add_patch(__import__("matplotlib").patches.Rectangle(
        (target_d * (1 - TOLERANCE), target_eta * (1 - TOLERANCE)), 2 * TOLERANCE * target_d,
        2 * TOLERANCE * target_eta, color="gold", alpha=0.35, lw=0, label="targets ± 3%"))
    axis.plot(target_d, target_eta, "k*", ms=13, mfc="gold", label="targets (seed): D = 0.0056, η = 1.74")
    for index, (label, d, d_err, eta, eta_err) in enumerate(lj):
        axis.errorbar(d, eta * 1e4, xerr=d_err, yerr=eta_err * 1e4, fmt="s", ms=6,
                      color=LJ_COLORS[index % len(LJ_COLORS)], capsize=3,
                      label=label)
    for kind, marker, color in (("periodic forcing", "o", "C3"), ("transverse current", "D", "C2")):
        first, count = True, 0
        for label, analytic, measured, method, is_default in mpc:
            if method != kind:
                continue
            d, d_err, eta, eta_err = measured
            axis.plot(analytic[0], analytic[1] * 1e4, marker, ms=6, mfc="none", color=color,
                      label=f"MPC, SRD formulas (arrow → the {kind} measurement)" if first else None)
            axis.annotate("", (d, eta * 1e4), (analytic[0], analytic[1] * 1e4),
                          arrowprops={"arrowstyle": "->", "color": color, "lw": 0.7, "alpha": 0.7})
            axis.errorbar(d, eta * 1e4, xerr=d_err, yerr=eta_err * 1e4, fmt=marker, ms=6 if not is_default else 9,
                          color=color, capsize=2,
                          label=(f"MPC measured, η by {kind}" if first else None))
            if is_default:
                axis.plot(d, eta * 1e4, "*", ms=15, color="k", mfc="none", label="default scene's MPC set (measured)")
            if zoom:
                axis.annotate(label.replace("MPC ", ""), (d, eta * 1e4), textcoords="offset points",
                              xytext=(5, 4 if count % 2 == 0 else -10), fontsize=5.5, color=color)
            first, count = False, count + 1
    axis.set_xlabel("D (nm²/ps)")
    axis.set_ylabel("η (10⁻⁴ Pa s)")
    if zoom:
        axis.set_xlim(0.0043, 0.0073), axis.set_ylim(1.2, 2.1)
        axis.set_title("zoom on the targets", fontsize=8)
    else:
        axis.set_title("stored measurements (validation/results); open: SRD formulas", fontsize=8)
        axis.figure.legend(*axis.get_legend_handles_labels(), fontsize=7, loc="lower center", ncol=3)


def main():
    parser = parser_for(__doc__, progress=False, user_paths=False)
    args = parser.parse_args()
    prepare_outputs(args)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    scene = openmm_mpc.Scene.default()
    mass_density = scene.state.number_density * scene.lennard_jones.mass
    lj, mpc = lj_points(), mpc_points(mass_density, scene.lennard_jones.mass)
    figure, axes = plt.subplots(1, 2, figsize=(13, 6.0))
    draw(axes[0], lj, mpc, zoom=False)
    draw(axes[1], lj, mpc, zoom=True)
    figure.suptitle("D–η plane: missing is an MPC set matched by measurement (issue 14, item 3); "
                    "the LJ squares at N = 2,048 are the state-point search (item 2)", fontsize=8)
    figure.tight_layout(rect=(0, 0.17, 1, 0.96))
    path = os.path.join(HERE, "..", "docs", "figures", "d_eta_plane.png")
    with replacing(path):
        figure.savefig(path, dpi=110)
    for label, d, d_err, eta, eta_err in lj:
        print(f"{label}: D = {d:.5f} ± {d_err:.5f} nm²/ps, η = {eta:.3e} ± {eta_err:.1e} Pa s")
    for label, analytic, (d, d_err, eta, eta_err), method, is_default in mpc:
        print(f"{label}{' [default]' if is_default else ''}: formulas D = {analytic[0]:.5f}, η = {analytic[1]:.3e}; "
              f"measured D = {d:.5f} ± {d_err:.5f}, η = {eta:.3e} ± {eta_err:.1e} Pa s ({method})")


if __name__ == "__main__":
    main()
