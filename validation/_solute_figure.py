"""The figure of validation/solute_structure.py: the end-to-end distribution, the polymer–solvent g(r),
every run's D_com with the pooled values, and the solvent density in the region's frame."""

import numpy as np

from _common import replacing
from _solute_pooling import EXAMPLE_SHELL_NM, by_variant, combined, label


def plot(runs, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, ((left, right), (third, fourth)) = plt.subplots(2, 2, figsize=(11, 8.4))
    pooled = combined(runs)
    for position, (key, members) in enumerate(by_variant(runs).items()):  # combined's order
        numbers = pooled[label(key)]  # D_com: every run, and the combined value
        d = [1e3 * result["com_D_corrected_nm2_per_ps"] for result in members]
        third.plot(np.full(len(d), position) + np.linspace(-0.15, 0.15, len(d)), d, "o", ms=4, alpha=0.6)
        error = numbers["com_D_error_over_runs"] or numbers["com_D_error_over_blocks"] or 0.0
        third.errorbar(position + 0.3, 1e3 * numbers["com_D_corrected_nm2_per_ps"], 1e3 * error, fmt="ks", capsize=3)
    third.set_xticks(range(len(pooled)), [short_label(name) for name in pooled], fontsize=5.5)
    third.set_ylabel("D_com + Yeh–Hummer (10⁻³ nm²/ps)")
    third.set_xlim(-0.5, len(pooled) - 0.3)
    styles = ("-", "--", ":", "-.", (0, (5, 1)), (0, (1, 3)))
    for (key, members), style in zip(by_variant(runs).items(), styles):  # the mean over a variant's runs
        edges = np.array(members[0]["end_to_end_bin_edges_nm"])
        histogram = np.mean([result["end_to_end_histogram_per_nm"] for result in members], axis=0)
        name = f"{label(key)} ({len(members)} runs)"
        left.step(edges[:-1], histogram, where="post", ls=style, label=name)
        right.plot(members[0]["g_r_nm"], np.mean([result["g"] for result in members], axis=0), ls=style, label=name)
        profiled = [result for result in members if "solvent_density_profile" in result]
        if profiled:  # the density in the region's frame, where the runs recorded it
            shells = np.array(profiled[0]["profile_edges_nm"])
            fourth.plot(np.cbrt(0.5 * (shells[1:] ** 3 + shells[:-1] ** 3)),
                        np.mean([result["solvent_density_profile"] for result in profiled], axis=0), ls=style,
                        marker=".", label=f"{label(key)} ({len(profiled)} runs)")
    left.set_xlabel("end-to-end distance (nm)")
    left.set_ylabel("probability density (1/nm)")
    right.set_xlabel("r (nm)")
    right.set_ylabel("g(r), polymer bead – solvent")
    fourth.axhline(1.0, color="0.6", lw=0.8)
    for result in runs:  # the shells' edges: the atomistic radius and the buffer's outer radius
        if result.get("atomistic_radius_nm"):
            shell = result.get("buffer_width_nm") or EXAMPLE_SHELL_NM  # the earliest runs recorded no width
            for edge in (result["atomistic_radius_nm"], result["atomistic_radius_nm"] + shell):
                fourth.axvline(edge, color="0.8", lw=0.8)
    fourth.set_xlabel("r from the region's centre (atomistic: the polymer's centre of mass), nm")
    fourth.set_ylabel("solvent density / its mean (shells of equal volume)")
    fourth.legend(fontsize=6, frameon=False, loc="lower right")
    handles, labels = left.get_legend_handles_labels()  # one legend under the panels
    figure.legend(handles, labels, loc="lower center", ncol=2, fontsize=7, frameon=False)
    figure.tight_layout(rect=(0, 0.08, 1, 1))
    with replacing(path):
        figure.savefig(path, dpi=110)


def short_label(name):
    """A variant's label broken into short lines for a tick."""
    return (name.replace("coupled, following every ", "coupled,\nfollowing ").replace(" steps", "")
            .replace(", buffer net force removed", ",\nno net force").replace(", region fixed", ",\nregion fixed")
            .replace(" nm shell", " nm\nshell").replace(", motion correction ", ",\nmotion ")
            .replace(", centre of mass tethered ", ",\ntethered ").replace(", table ", ",\ntable "))
