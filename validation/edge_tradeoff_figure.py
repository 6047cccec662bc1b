"""Validation (issue 15): the core's density against the dip at its edge, for the tables of the edge diagnostic.

Reads the profiles the diagnostic of docs/validation.md §11 wrote at rest (``profiles.py --subdivide 3``,
``validation/results/edge_diagnostic_profiles_*.json``) and plots, for each table, the core's mean
density over 1.2–2.0 nm against the lowest and the highest sub-shell over 1.9–3.2 nm, relative to
the nominal density, with each table's label.

    python validation/edge_tradeoff_figure.py --figure docs/figures/sphere_edge_tradeoff.png   (a second)
"""

import json
import os

import numpy as np

import openmm_mpc

from _common import parser_for, prepare_outputs, replacing

HERE = os.path.dirname(os.path.abspath(__file__))
#: The profiles (their file's suffix) and how the figure names them; the shell-only ones are joined by lines.
SERIES = {"shell-only steps from the example's table": [("example", "shipped"), ("fine1g1_example", "+1"),
                                                         ("fine2g1.5_example", "+2")],
          "shell-only steps from the flat table": [("flat", "flat"), ("flatfine1", "+1"), ("flatfine2", "+2"),
                                                   ("flatfine3", "+3")],
          "steps reaching 0.3 nm into the core (prototype)": [("fine2g1.5_example", "+2"), ("reach1", "+1 in"),
                                                               ("reach2", "+2 in")],
          "the same from the flat table (steps 4, 5: gain 2)": [("flat", "flat"), ("flatreach1", "+1 in"), ("flatreach2", "+2 in"),
                                           ("flatreach3", "+3 in"), ("flatreach4g2", "+4"),
                                           ("flatreach5g2", "+5")],
          "one smooth shape (the table's step along |dw/dr|)": [("smooth_example", "example"),
                                                                 ("smooth_flat", "flat")]}


def deviations(path, density):
    with open(path) as stream:
        profile = json.load(stream)
    r = np.array(profile["sub_bin_r_nm"])
    excess = np.array(profile["sub_bin_density_nm3"]) / density - 1.0
    band = (r > 1.9) & (r < 3.2)
    return excess[(r > 1.2) & (r < 2.0)].mean(), excess[band].min(), excess[band].max()


def main():
    parser = parser_for(__doc__, progress=False)
    parser.add_argument("--figure", default=os.path.join(HERE, "..", "docs", "figures", "sphere_edge_tradeoff.png"))
    args = parser.parse_args()
    prepare_outputs(args, args.figure)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    density = openmm_mpc.Scene.from_toml(os.path.join(HERE, "scenes", "polymer_sphere_2p3.toml")).state.number_density
    figure, axis = plt.subplots(figsize=(8, 6))
    for (name, members), color in zip(SERIES.items(), ("C0", "C1", "C2", "C4", "C3")):
        points = np.array([deviations(os.path.join(HERE, "results", f"edge_diagnostic_profiles_{key}.json"), density)
                           for key, _ in members])
        axis.plot(100 * points[:, 0], 100 * points[:, 1], "o-" if "shell-only" in name else "s:" if "smooth" in name else "s-", color=color,
                  label=name + " (lowest)")
        axis.plot(100 * points[:, 0], 100 * points[:, 2], "^", color=color, alpha=0.5, ms=4)
        for (core, low, _), (_, text) in zip(points, members):
            axis.annotate(text, (100 * core, 100 * low), textcoords="offset points", xytext=(4, -10), fontsize=7,
                          color=color)
    axis.axhspan(-2, 2, color="0.9", zorder=0)
    axis.axvspan(-2, 2, color="0.95", zorder=0)
    axis.set_xlabel("core's density over 1.2–2.0 nm − nominal (%)")
    axis.set_ylabel("lowest (o) and highest (^) sub-shell over 1.9–3.2 nm (%)")
    axis.set_title("R = 2.3 nm, 0.7 nm shell, at rest: the core's density against the dip at its edge", fontsize=9)
    axis.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=2)
    figure.tight_layout()
    with replacing(args.figure):
        figure.savefig(args.figure, dpi=110)


if __name__ == "__main__":
    main()
