"""The polymer–solvent g(r) split into the core's density and the structure at that density (issue 15).

A diagnostic of solute_structure.py's runs, not a change of their analysis. That script normalises
g(r) by the solvent's mean number density over the whole box, so a core denser than the box's
mean by a fraction δ lifts the whole g(r) by 1 + δ, and a tail that differs from the atomistic box's
may be the core's density rather than the solvation structure. Here each run's g(r) is also divided
by its own solvent density over ``--density-shells`` (default 1.2–2.0 nm from the region's centre;
the atomistic box: from the polymer's centre of mass, which the region follows): out of reach of
the polymer's beads (their farthest stays within 1.4 nm of the centre) and inside the 2.3 nm core
before the buffer force of tables reaching 0.3 nm into it (table M of docs/validation.md §11f reaches
0.7 nm, and its step on 1.6–2.0 nm lies in this band). That density, over the mean, is δ + 1.

For every variant of the files (_solute_pooling.by_variant: the atomistic box is the reference) it
prints and writes: δ; the largest deviation of the solvent's density in the region's frame (the runs'
mean profile on its equal-volume shells, alone and merged 2 and 5 at a time, over 1.2–3.5 nm, and
on the 16 equal-volume shells that profiles.py's at-rest criterion reads); the
g(r) tail over 1.0–1.5 nm and the first peak, raw and divided by δ + 1; per bin of those and of the
end-to-end distribution, the difference from the atomistic box in combined standard errors (over
runs), with how many bins lie beyond two and the sum of z², each beside what noise alone gives
(``chance``); and a figure of the g(r)'s differences both ways.

    python validation/solute_gr_density.py validation/results/solute_structure.json \\
        validation/results/solute_structure_reach7.json          (seconds)
"""

import json
import os

import numpy as np

from _common import parser_for, prepare_outputs, replacing
from _solute_pooling import by_variant, earlier_runs, label

HERE = os.path.dirname(os.path.abspath(__file__))
TAIL_NM = (1.0, 1.5)
#: The region's frame: shells of the runs' profile merged this many at a time, and where they are read (nm).
FRAME_MERGES = (1, 2, 5)
FRAME_SPAN_NM = (1.2, 3.5)
#: The at-rest criterion's shells (profiles.py): this many of equal volume out to the profile's outer edge.
CRITERION_SHELLS = 16


def shell_density(run, shells):
    """The solvent's density over the box's mean in the equal-volume shells whose middles lie in ``shells`` (nm)."""
    edges = np.asarray(run["profile_edges_nm"])
    middles, volumes = 0.5 * (edges[1:] + edges[:-1]), np.diff(edges**3)
    inside = (middles >= shells[0]) & (middles <= shells[1])
    return float(np.asarray(run["solvent_density_profile"])[inside] @ volumes[inside] / volumes[inside].sum())


def onto_shells(profile, edges, targets):
    """A density ``profile`` on the shells between ``edges`` put onto the shells between ``targets`` (nm)
    by volume overlap, uniform within each of its own shells (``targets`` a subset of ``edges``: merged)."""
    edges, targets = np.asarray(edges), np.asarray(targets)
    cumulative = np.concatenate([[0.0], np.cumsum(np.asarray(profile) * np.diff(edges**3))])
    return np.diff(np.interp(targets**3, edges**3, cumulative)) / np.diff(targets**3)


def largest_deviation(values, targets, span):
    """The index of the shell between ``targets`` (nm) whose middle lies in ``span`` and whose value is
    farthest from 1, and the shells' middles."""
    middles = 0.5 * (targets[1:] + targets[:-1])
    inside = np.nonzero((middles >= span[0]) & (middles <= span[1]))[0]
    return inside[int(np.argmax(np.abs(values[inside] - 1.0)))], middles


def region_frame(runs, merges=FRAME_MERGES, span=FRAME_SPAN_NM):
    """The largest deviation of the runs' mean solvent density (over the box's mean) from 1 in the region's
    frame, on its equal-volume shells merged ``merges`` at a time, over the merged shells whose middles lie
    in ``span``: {merge: (deviation, middle in nm)}."""
    edges = np.asarray(runs[0]["profile_edges_nm"])
    profile = np.mean([np.asarray(run["solvent_density_profile"]) for run in runs], axis=0)
    largest = {}
    for merge in merges:
        targets = edges[:len(profile) // merge * merge + 1:merge]
        merged = onto_shells(profile, edges, targets)
        worst, middles = largest_deviation(merged, targets, span)
        largest[merge] = (float(merged[worst] - 1.0), float(middles[worst]))
    return largest


def on_criterion_shells(runs, count=CRITERION_SHELLS, span=FRAME_SPAN_NM):
    """The region frame on the at-rest criterion's ``count`` equal-volume shells: each run's profile put onto
    them by volume overlap (:func:`onto_shells`), then the largest deviation of the runs' mean from 1 over
    the shells whose middles lie in ``span``: (deviation, its error over runs, middle nm)."""
    edges = np.asarray(runs[0]["profile_edges_nm"])
    targets = edges[-1] * np.cbrt(np.linspace(0.0, 1.0, count + 1))
    mean, error = mean_and_error([onto_shells(run["solvent_density_profile"], edges, targets) for run in runs])
    worst, middles = largest_deviation(mean, targets, span)
    return float(mean[worst] - 1.0), float(error[worst]), float(middles[worst])


def mean_and_error(rows):
    rows = np.asarray(rows)
    return rows.mean(0), rows.std(0, ddof=1) / np.sqrt(len(rows))


def summary(runs, shells):
    """Per-bin g(r), raw and over the core's density, with the runs' mean δ and the curves' errors."""
    radii = np.asarray(runs[0]["g_r_nm"])
    densities = np.array([shell_density(run, shells) for run in runs])
    raw = [np.asarray(run["g"]) for run in runs]
    scaled = [g / density for g, density in zip(raw, densities)]
    tail = (radii >= TAIL_NM[0]) & (radii <= TAIL_NM[1])
    out = {"runs": len(runs), "r_nm": radii}
    out["core_density_excess"], out["core_density_error"] = mean_and_error(densities - 1.0)
    for merge, (deviation, middle) in region_frame(runs).items():
        out[f"region_frame_{merge}_largest_deviation"], out[f"region_frame_{merge}_at_nm"] = deviation, middle
    (out["region_frame_criterion_shells_largest_deviation"], out["region_frame_criterion_shells_error"],
     out["region_frame_criterion_shells_at_nm"]) = on_criterion_shells(runs)
    end_to_end_edges = np.asarray(runs[0]["end_to_end_bin_edges_nm"])
    out["end_to_end_nm"] = 0.5 * (end_to_end_edges[1:] + end_to_end_edges[:-1])
    out["end_to_end"], out["end_to_end_error"] = mean_and_error([run["end_to_end_histogram_per_nm"] for run in runs])
    for name, curves in (("raw", raw), ("over_core_density", scaled)):
        out[name], out[name + "_error"] = mean_and_error(curves)
        out[name + "_tail"], out[name + "_tail_error"] = mean_and_error([g[tail].mean() for g in curves])
        out[name + "_first_peak"], _ = mean_and_error([g.max() for g in curves])
    return out


#: The curves compared bin by bin with the atomistic box, and the key of each one's bin middles (nm).
COMPARED = {"raw": "r_nm", "over_core_density": "r_nm", "end_to_end": "end_to_end_nm"}


def compared(numbers, reference):
    """The differences from the reference per bin (curve, error, z where either curve is nonzero)."""
    result = {}
    for name in COMPARED:
        difference = numbers[name] - reference[name]
        error = np.hypot(numbers[name + "_error"], reference[name + "_error"])
        z = np.where(error > 0, difference / np.where(error > 0, error, 1.0), 0.0)
        result[name] = (difference, error, z)
    return result


def chance(z, error, runs, reference_error, reference_runs):
    """What noise alone gives the bins with an error, each z a Welch t (its two errors over ``runs`` and
    ``reference_runs`` runs): (bins beyond 2, that expected, Σz², that expected). The bins are taken as
    independent; neighbours share runs, so the true spread of both counts is wider."""
    from scipy import stats

    used = np.hypot(error, reference_error) > 0
    a, b = np.asarray(error)[used] ** 2, np.asarray(reference_error)[used] ** 2
    dof = (a + b) ** 2 / (a**2 / (runs - 1) + b**2 / (reference_runs - 1))
    z = np.asarray(z)[used]
    return (int(np.sum(np.abs(z) > 2)), float(np.sum(2 * stats.t.sf(2.0, dof))), float(np.sum(z**2)),
            float(np.sum(np.where(dof > 2, dof / np.maximum(dof - 2, 1e-300), np.inf))))


def main():
    parser = parser_for(__doc__, progress=False)
    parser.add_argument("results", nargs="+", metavar="RESULT.json", help="solute_structure.py result files")
    parser.add_argument("--density-shells", type=float, nargs=2, default=[1.2, 2.0], metavar=("FROM", "TO"),
                        help="nm from the centre: where the core's density is read (default 1.2 2.0)")
    parser.add_argument("--min-runs", type=int, default=8, help="variants with fewer runs are left out (default 8)")
    parser.add_argument("--out", default=os.path.join(HERE, "results", "solute_gr_density.json"))
    parser.add_argument("--figure", default=os.path.join(HERE, "..", "docs", "figures", "solute_gr_density.png"))
    args = parser.parse_args()
    if not 0 <= args.density_shells[0] < args.density_shells[1]:
        raise SystemExit(f"--density-shells: FROM and TO with 0 <= FROM < TO nm, got {args.density_shells}")
    if args.min_runs < 2:
        raise SystemExit(f"--min-runs: at least 2 (an error over runs), got {args.min_runs}")
    prepare_outputs(args, args.out, args.figure)
    runs = [run for path in args.results for run in earlier_runs(path) if "profile_edges_nm" in run and "g" in run]
    groups = {label(key): members for key, members in by_variant(runs).items() if len(members) >= args.min_runs}
    if "atomistic" not in groups:
        raise SystemExit(f"results: fewer than --min-runs ({args.min_runs}) atomistic runs with profiles to compare with")
    numbers = {name: summary(members, args.density_shells) for name, members in groups.items()}
    reference = numbers["atomistic"]
    written = {}
    for name, entry in numbers.items():
        written[name] = {key: float(value) for key, value in entry.items() if np.ndim(value) == 0}
        print(f"{name} ({entry['runs']} runs): core density {100 * entry['core_density_excess']:+.2f} ± "
              f"{100 * entry['core_density_error']:.2f}%; tail {entry['raw_tail']:.4f} ± {entry['raw_tail_error']:.4f}, "
              f"over the core's density {entry['over_core_density_tail']:.4f} ± {entry['over_core_density_tail_error']:.4f}")
        print("  region frame, largest over {}-{} nm: ".format(*FRAME_SPAN_NM) + ", ".join(
            f"{100 * entry[f'region_frame_{m}_largest_deviation']:+.1f}% at {entry[f'region_frame_{m}_at_nm']:.2f} nm "
            f"({m} shell{'s' if m > 1 else ''} merged)" for m in FRAME_MERGES)
              + f"; on the at-rest criterion's {CRITERION_SHELLS} shells "
              f"{100 * entry['region_frame_criterion_shells_largest_deviation']:+.2f} ± "
              f"{100 * entry['region_frame_criterion_shells_error']:.2f}% at "
              f"{entry['region_frame_criterion_shells_at_nm']:.2f} nm")
        if name == "atomistic":
            continue
        for kind, (difference, error, z) in compared(entry, reference).items():
            worst = int(np.argmax(np.abs(z)))
            beyond, beyond_by_chance, chi2, chi2_by_chance = chance(
                z, entry[kind + "_error"], entry["runs"], reference[kind + "_error"], reference["runs"])
            at = float(entry[COMPARED[kind]][worst])
            written[name].update({kind + "_largest_z": float(z[worst]), kind + "_largest_z_at_nm": at,
                                  kind + "_bins_beyond_2_errors": beyond, kind + "_bins_beyond_2_by_chance": beyond_by_chance,
                                  kind + "_sum_z2": chi2, kind + "_sum_z2_by_chance": chi2_by_chance})
            print(f"  {kind}: largest |z| {abs(z[worst]):.1f} at {at:.2f} nm; {beyond} of {np.sum(error > 0)} bins "
                  f"beyond 2 errors ({beyond_by_chance:.1f} by chance); sum of z^2 {chi2:.1f} ({chi2_by_chance:.1f} by chance)")
    written["density_shells_nm"] = list(args.density_shells)
    with replacing(args.out), open(args.out, "w") as stream:
        json.dump(written, stream, indent=1)
    with replacing(args.figure):
        plot(numbers, args.figure)


def plot(numbers, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    reference = numbers["atomistic"]
    figure, axes = plt.subplots(2, 1, figsize=(8, 7.5), sharex=True)
    for name, entry in numbers.items():
        if name == "atomistic":
            continue
        for axis, kind in zip(axes, ("raw", "over_core_density")):
            difference, error, _ = compared(entry, reference)[kind]
            short = name.replace("coupled, following every 10 steps, buffer net force removed, ", "")
            line = axis.plot(entry["r_nm"], difference, label=f"{short} ({entry['runs']} runs)")[0]
            axis.fill_between(entry["r_nm"], difference - 2 * error, difference + 2 * error, alpha=0.25,
                              color=line.get_color(), lw=0)
    axes[0].set_ylabel("g − g_atomistic\n(over the mean density)")
    axes[1].set_ylabel("g − g_atomistic\n(each over its core's density)")
    for axis in axes:
        axis.axhline(0.0, color="k", lw=0.6)
        axis.axvspan(*TAIL_NM, color="0.9", zorder=0)
    axes[0].set_title("coupled (region following, net force removed) − atomistic; bands ± 2 errors over runs; "
                      "grey: the tail's 1.0–1.5 nm", fontsize=8)
    axes[1].set_xlabel("polymer bead – solvent distance r (nm)")
    figure.legend(*axes[0].get_legend_handles_labels(), loc="lower center", fontsize=6.5, ncol=1)
    figure.tight_layout(rect=(0, 0.12, 1, 1))
    figure.savefig(path, dpi=130)


if __name__ == "__main__":
    main()
