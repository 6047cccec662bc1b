"""Validation: ``match --measured`` on the default scene, and the MPC fluid's reachable D–η region (issue 14, item 3).

1. ``matched_parameters(scene, measured=True)`` (what ``python -m openmm_mpc match --measured`` runs)
   on the default scene: with the cell size dividing the box (there, only a = 0.7 nm has 3–20
   particles per cell) and with the cell size free (the box then rounded to whole cells), each
   timed; every confirmation run is stored.
2. The figure: measured D against measured η of every set run here and in
   ``mpc_diffusion_model.py`` (``validation/results/mpc_diffusion_model.json``), with the targets'
   ±3% box, and for several M the smallest D the calibrated model reaches at each η over Δt and α
   (c from that file's fit, η = formula × the measured η/formula of its sets with λ/a < 0.15,
   interpolated in M).

    python validation/mpc_match_measured.py                 (a few minutes on one thread)
    python validation/mpc_match_measured.py --figure-only   (seconds: redraw from the stored results)
        → validation/results/mpc_match_measured.json, docs/figures/mpc_reachable.png
"""

import json
import os
import time

import numpy as np

import openmm_mpc
from openmm_mpc._units import PASCAL_SECOND_PER_MD_VISCOSITY as PA_S
from openmm_mpc.run.match import matched_parameters
from openmm_mpc.transport.analytic import srd_coefficient_arrays
from openmm_mpc.transport.diffusion_model import collective_diffusion
from openmm_mpc.transport.matching import SEED_DIFFUSION, SEED_VISCOSITY_PA_S
from openmm_mpc._units import BOLTZMANN

from _common import parser_for, prepare_outputs, replacing

HERE = os.path.dirname(os.path.abspath(__file__))
RESULTS = os.path.join(HERE, "results", "mpc_match_measured.json")
MODEL_RESULTS = os.path.join(HERE, "results", "mpc_diffusion_model.json")
FIGURE = os.path.join(HERE, "..", "docs", "figures", "mpc_reachable.png")
TOLERANCE = 0.03
ENVELOPE_M = (3, 4, 5, 7, 10, 20)


def run_matches(scene):
    results = {}
    for name, free in (("cell_size_dividing_the_box", False), ("cell_size_free", True)):
        start = time.perf_counter()
        _, data = matched_parameters(scene, SEED_DIFFUSION, SEED_VISCOSITY_PA_S, free_cell_size=free, measured=True,
                                     measured_tolerance=TOLERANCE)
        data["command_wall_seconds"] = time.perf_counter() - start
        results[name] = data
        print(json.dumps({key: value for key, value in data.items() if key != "confirmation_history"}), flush=True)
    return results


def smallest_model_diffusion(scene, particles_per_cell, radius_per_cell, viscosity_ratio, eta_grid):
    """For each η of ``eta_grid`` (MD units) the smallest model D over Δt (whole MD steps) and α, with η within 1%."""
    n, T, m, dt = (scene.state.number_density, scene.state.temperature, scene.lennard_jones.mass,
                   scene.run.time_step)
    a = (particles_per_cell / n) ** (1 / 3)
    intervals = np.arange(1, 400)[:, None] * dt
    alpha = np.radians(np.linspace(5.0, 180.0, 351))[None, :]
    nu_kin, nu_col, kinetic = srd_coefficient_arrays(a, intervals, alpha, particles_per_cell, m, BOLTZMANN * T)
    eta = viscosity_ratio * n * m * (nu_kin + nu_col)
    diffusion = kinetic + collective_diffusion(T, eta, a, radius_per_cell)
    smallest = np.full(eta_grid.shape, np.nan)
    for index, value in enumerate(eta_grid):
        near = np.abs(eta / value - 1) < 0.01
        if near.any():
            smallest[index] = diffusion[near].min()
    return smallest


def draw(scene, matches, model):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, axis = plt.subplots(figsize=(10.5, 5.5))
    D0, eta0 = SEED_DIFFUSION, SEED_VISCOSITY_PA_S
    axis.add_patch(matplotlib.patches.Rectangle((eta0 * (1 - TOLERANCE), D0 * (1 - TOLERANCE)), 2 * TOLERANCE * eta0,
                                                2 * TOLERANCE * D0, color="0.85", zorder=0, label="targets ±3%"))
    axis.plot([eta0], [D0], "k+", markersize=12)
    sets = model["sets"]
    # The η ratio of the liquid-like sets only (λ/a < 0.15): the gas-like one has another η/formula.
    liquid = [row for row in sets if row["mean_free_path_over_a"] < 0.15]
    ratios = np.array([row["eta_measured_over_formula"] for row in liquid])
    Ms = np.array([row["particles_per_cell"] for row in liquid])
    order = np.argsort(Ms)
    eta_grid = np.linspace(0.80, 1.25, 91) * eta0 / PA_S
    colours = plt.cm.viridis(np.linspace(0, 0.9, len(ENVELOPE_M)))
    for colour, M in zip(colours, ENVELOPE_M):
        ratio = float(np.interp(M, Ms[order], ratios[order]))
        smallest = smallest_model_diffusion(scene, M, model["radius_per_cell_fit"], ratio, eta_grid)
        axis.plot(eta_grid * PA_S, smallest, color=colour, lw=1.2, label=f"model: smallest D at M = {M} (reachable: above)")
    for row in sets:
        axis.errorbar(row["eta_measured_Pa_s"], row["D_measured_nm2_per_ps"], xerr=row["eta_measured_error_Pa_s"],
                      yerr=row["D_measured_error"], fmt="o", color="C3", ms=4, capsize=2)
        axis.annotate(f"M{row['particles_per_cell']:g} {row['collision_interval_steps']}s {row['rotation_angle_deg']:g}°",
                      (row["eta_measured_Pa_s"], row["D_measured_nm2_per_ps"]), fontsize=6, xytext=(3, 3),
                      textcoords="offset points")
    axis.plot([], [], "o", color="C3", ms=4, label="validation sets, measured")
    markers = {"cell_size_dividing_the_box": ("s", "C0", "match --measured, a dividing the box"),
               "cell_size_free": ("D", "C1", "match --measured --free-cell-size")}
    for name, data in matches.items():
        marker, colour, label = markers[name]
        for row in data["confirmation_history"]:
            axis.errorbar(row["eta_measured_Pa_s"], row["D_measured_nm2_per_ps"], xerr=row["eta_measured_error_Pa_s"],
                          yerr=row["D_measured_error"], fmt=marker, color=colour, ms=5, capsize=2, mfc="none")
        axis.errorbar(data["eta_Pa_s"], data["D_nm2_per_ps"], xerr=data["eta_measured_error_Pa_s"],
                      yerr=data["D_measured_error"], fmt=marker, color=colour, ms=7,
                      label=f"{label}: kept (a = {data['cell_size_nm']:.3g} nm, {data['collision_interval_steps']} steps, "
                            f"{data['rotation_angle_deg']:.3g}°)")
    axis.set_xlabel("measured η (Pa s)")
    axis.set_ylabel("measured D (nm²/ps, Yeh–Hummer corrected)")
    axis.set_xlim(0.80 * eta0, 1.25 * eta0)
    axis.set_ylim(0.75 * D0, 1.35 * D0)
    axis.set_title(f"MPC fluid at n = {scene.state.number_density:.4g} nm⁻³, T = {scene.state.temperature:g} K: "
                   f"reachable D–η (c = {model['radius_per_cell_fit']:.3f})", fontsize=9)
    axis.legend(fontsize=6.5, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    figure.tight_layout()
    with replacing(FIGURE):
        figure.savefig(FIGURE, dpi=150)


def main():
    parser = parser_for(__doc__, user_paths=False)
    parser.add_argument("--figure-only", action="store_true", help="redraw the figure from the stored results")
    args = parser.parse_args()
    prepare_outputs(args)
    scene = openmm_mpc.Scene.formula_matched()
    if args.figure_only:
        with open(RESULTS) as stream:
            matches = json.load(stream)
    else:
        matches = run_matches(scene)
        with replacing(RESULTS):
            with open(RESULTS, "w") as stream:
                json.dump(matches, stream, indent=2)
    with open(MODEL_RESULTS) as stream:
        model = json.load(stream)
    draw(scene, matches, model)


if __name__ == "__main__":
    main()
