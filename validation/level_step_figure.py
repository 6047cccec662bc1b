"""Validation (issue 15): the density at rest across the 0.7 nm shell for the 13-pass tables of §11e.

Reads the profiles that docs/validation.md §11e wrote at rest (``profiles.py --subdivide 3``, 13
thermostat passes, ``validation/results/profiles_sphere_2p3_passes13_*_2ns.json`` and the example's
5 ns check) and plots each table's sub-shell density over ρ0 against r: the level steps in the upper
panel, the steps at the core's edge (from table C) in the lower one, with the 2% band and R.

    python validation/level_step_figure.py --figure docs/figures/sphere_level_step.png   (a second)
"""

import json
import os

import numpy as np

import openmm_mpc

from _common import parser_for, prepare_outputs, replacing

HERE = os.path.dirname(os.path.abspath(__file__))
RESULTS = os.path.join(HERE, "results")
EXAMPLE = "profiles_sphere_2p3_reach7_passes13_5ns.json"
#: Per panel: (the profile's file, its label); the first of each is drawn in black.
PANELS = {"the level step (from the example's table)": [
              (EXAMPLE, "the example's table, 5 ns"),
              ("profiles_sphere_2p3_passes13_level_2ns.json", "A: level on 2.30-2.45 nm"),
              ("profiles_sphere_2p3_passes13_level_fine_2ns.json", "B: A + fine step"),
              ("profiles_sphere_2p3_passes13_level_2p0_2p6_2ns.json", "C: level on 2.00-2.60 nm"),
              ("profiles_sphere_2p3_passes13_level_2p0_2p9_2ns.json", "D: level on 2.00-2.90 nm")],
          "steps at the core's edge (from C)": [
              ("profiles_sphere_2p3_passes13_level_2p0_2p6_2ns.json", "C"),
              ("profiles_sphere_2p3_passes13_level_fine_g1_2ns.json", "E: fine step in the reach, gain 1"),
              ("profiles_sphere_2p3_passes13_level_edge_g4_2ns.json", "H: fine step on 2.0-2.5 nm, gain 4"),
              ("profiles_sphere_2p3_passes13_level_bridged_2ns.json", "J: the notch at R bridged")]}


def sub_shells(name, density):
    """The sub-shells' r (nm) and density over ``density`` − 1 from a profiles.py result in validation/results."""
    with open(os.path.join(RESULTS, name)) as stream:
        profile = json.load(stream)
    return np.array(profile["sub_bin_r_nm"]), np.array(profile["sub_bin_density_nm3"]) / density - 1.0


def main():
    parser = parser_for(__doc__, progress=False)
    parser.add_argument("--config", default=os.path.join(HERE, "scenes", "polymer_sphere_2p3_reach7_passes13.toml"),
                        help="the scene the profiles were run in (its density, R and shell)")
    parser.add_argument("--figure", default=os.path.join(HERE, "..", "docs", "figures", "sphere_level_step.png"))
    args = parser.parse_args()
    prepare_outputs(args, args.figure)
    scene = openmm_mpc.Scene.from_toml(args.config)
    missing = [name for series in PANELS.values() for name, _ in series
               if not os.path.exists(os.path.join(RESULTS, name))]
    if missing:
        raise SystemExit(f"results: not there yet: {', '.join(missing)}")
    with replacing(args.figure):
        plot(scene, args.figure)


def plot(scene, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    density = scene.state.number_density
    radius, outer = scene.geometry.atomistic_radius, scene.geometry.outer_radius
    figure, axes = plt.subplots(2, 1, figsize=(8, 7), sharex=True)
    for axis, (title, series) in zip(axes, PANELS.items()):
        for index, (name, label) in enumerate(series):
            r, excess = sub_shells(name, density)
            axis.plot(r, 100 * excess, "-o", ms=2.5, lw=1.6 if index == 0 else 1.0,
                      color="k" if index == 0 else None, label=label)
        axis.axhspan(-2, 2, color="0.92", zorder=0)
        axis.axvspan(radius, outer, color="tab:blue", alpha=0.06, zorder=0)
        axis.axvline(radius, color="0.4", lw=0.6, ls="--")
        axis.axhline(0, color="k", lw=0.5)
        axis.set_ylabel("ρ/ρ0 − 1 (%), sub-shells")
        axis.set_title(title, fontsize=9)
        axis.legend(fontsize=7, loc="lower left")
    axes[1].set_xlabel("r from the region's centre (nm); grey band: ±2%; blue: the shell; dashed: R")
    figure.suptitle("13 thermostat passes, at rest, 2 ns each (the example's table: 5 ns)", fontsize=9)
    figure.tight_layout()
    figure.savefig(path, dpi=130)


if __name__ == "__main__":
    main()
