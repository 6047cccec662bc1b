"""The VACF tails of the MPC-like systems in the 7 nm box and in larger boxes, side by side (docs §7).

Reads what vacf_tails.py and mpc_vacf_large_box.py saved and plots, per system, the measured
C(t)/C(0) + 2/(3N) divided by each run's own continuum prediction (2/(3n)) [4π(D + ν)t]^(−3/2):
a t^(−3/2) tail with the predicted amplitude is the line at 1, and a flatter exponent is a
rising curve. Runs whose files are missing are skipped. The legend gives each run's exponent with
its fit error (:func:`~openmm_mpc.transport.tails.fit_tail`; the block errors are in the runs'
figures), or why it has none.

    python validation/vacf_box_size.py   (seconds) → docs/figures/vacf_box_size.png
"""

import json
import os

import numpy as np

from openmm_mpc.transport.tails import fit_tail

from _common import parser_for, replacing, prepare_outputs

HERE = os.path.dirname(os.path.abspath(__file__))
RESULTS = os.path.join(HERE, "results")
# (system, label, results stem, system name in it); the npz beside a vacf_tails JSON holds the curves.
RUNS = [("w0.5", "7 nm, 1500 ps", "vacf_tails_w05_long", "w0.5"),
        ("w0.5", "14 nm, 500 ps", "vacf_tails_w05_box14", "w0.5"),
        ("w0.25", "7 nm, 500 ps", "vacf_tails_exponents_b", "w0.25"),
        ("w0.25", "14 nm, 500 ps", "vacf_tails_w025_box14", "w0.25"),
        ("mpc", "7 nm, 500 ps", "vacf_tails_exponents", "mpc"),
        ("mpc", "33.6 nm, 3000 ps", "mpc_vacf_large_box", None)]


def load(stem, system):
    path = os.path.join(RESULTS, stem + ".json")
    if not os.path.exists(path):
        return None
    with open(path) as stream:
        data = json.load(stream)
    if system is None:  # mpc_vacf_large_box.py: one record with its curves inside
        t, c, err, lattice = (np.array(data[key]) for key in ("_t", "_c", "_err", "_lattice"))
        continuum = np.array(data["_continuum"])
        return t, c + data["k0_offset"], err, continuum, fit_tail(t, c + data["k0_offset"], err, data["fit_window_ps"])
    record = next(entry for entry in data if entry["system"] == system)
    curves = np.load(os.path.join(RESULTS, stem + "_curves.npz"))
    t, c, err, continuum = (curves[f"{system}_{key}"] for key in ("t", "c", "err", "continuum"))
    return t, c + record["k0_offset"], err, continuum, fit_tail(t, c + record["k0_offset"], err, record["fit_window_ps"])


def main():
    prepare_outputs(parser_for(__doc__, progress=False, user_paths=False).parse_args())
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    systems = ["w0.5", "w0.25", "mpc"]
    figure, axes = plt.subplots(1, 3, figsize=(14, 3.8))
    for axis, system in zip(axes, systems):
        for index, (name, label, stem, key) in enumerate(run for run in RUNS if run[0] == system):
            loaded = load(stem, key)
            if loaded is None:
                continue
            t, c, err, continuum, fit = loaded
            shown = (t >= 1.0) & np.isfinite(continuum)
            axis.errorbar(t[shown], c[shown] / continuum[shown], yerr=err[shown] / continuum[shown], fmt="o-",
                          ms=2, lw=0.6, color=f"C{index}", label=f"{label}: {fit.label()}")
        axis.axhline(1.0, color="k", lw=0.8)
        axis.set_xscale("log")
        axis.set_ylim(-1.0, 2.5)
        axis.set_xlabel("t (ps)")
        axis.set_title(system, fontsize=9)
        axis.legend(fontsize=6, loc="upper left")
    axes[0].set_ylabel("(C(t)/C(0) + 2/(3N)) / continuum prediction")
    figure.tight_layout()
    path = os.path.join(HERE, "..", "docs", "figures", "vacf_box_size.png")
    with replacing(path):
        figure.savefig(path, dpi=110)
    print(path)


if __name__ == "__main__":
    main()
