"""How validation/solute_structure.py's runs pool: the variant a run belongs to, the pooled numbers, the file.

Kept apart from the script that runs them, so that its analyses (the figure, solute_gr_density.py)
read stored runs without building a model.
"""

import hashlib
import json
import os

import numpy as np

from _common import replacing

#: The buffer width and radius of the example's sphere until the fourteenth session, nm (R = 2.3 nm since):
#: the earliest runs recorded neither, and the labels name a sphere only where it differs from this one.
EXAMPLE_SHELL_NM, EXAMPLE_RADIUS_NM = 0.7, 2.0


def table_digest(path):
    """The first 16 hex digits of the SHA-256 of a buffer-force table's bytes."""
    with open(path, "rb") as stream:
        return hashlib.sha256(stream.read()).hexdigest()[:16]


def variant(result):
    """The runs that pool into one number: the kind, and for the coupled box how often its region
    follows, whether it streams (MPCStreamingIntegrator, the default) or not (VerletIntegrator), the
    buffer's net force and motion correction, the shell's width, the tether, the sphere's radius, the
    motion correction's shape, its reach into the core, its table's digest (or name, or nothing: older runs)
    and the cell thermostat's passes between collisions (older runs did not record them: None)."""
    if result["kind"] == "atomistic":
        return ("atomistic", None, None, False, None, 0.0, 0.0, None, "table", 0.0, None, None)
    return (result["kind"], result.get("follow_interval"), result.get("integrator", "MPCStreamingIntegrator"),
            result.get("buffer_net_force_removed", False), result.get("buffer_width_nm") or EXAMPLE_SHELL_NM,
            result.get("buffer_motion_correction_ps", 0.0), result.get("com_tether_kJ_per_mol_nm2", 0.0),
            result.get("atomistic_radius_nm") or EXAMPLE_RADIUS_NM, result.get("buffer_motion_correction_shape", "table"),
            result.get("buffer_core_reach_nm", 0.0),
            result.get("buffer_force_table_sha256") or result.get("buffer_force_table"),
            result.get("thermostat_passes_between_collisions"))


def label(key):
    kind, follow_interval, integrator, net_force_removed, shell, motion_correction, tether, radius, shape, reach, table, \
        passes = key
    if kind == "atomistic":
        return kind
    where = f"following every {follow_interval} steps" if follow_interval else "region fixed"
    return (f"{kind}, {where}" + (", Verlet" if integrator == "VerletIntegrator" else "")
            + (", buffer net force removed" if net_force_removed else "")
            + (f", R = {radius:g} nm" if radius != EXAMPLE_RADIUS_NM else "")
            + (f", {shell:g} nm shell" if shell != EXAMPLE_SHELL_NM else "")
            + (f", motion correction {motion_correction:g} ps" if motion_correction else "")
            + (f" ({shape} shape)" if shape != "table" else "")
            + (f", force reaching {reach:g} nm into the core" if reach else "")
            + (f", centre of mass tethered ({tether:g} kJ/mol/nm2)" if tether else "")
            + (f", table {table}" if table else "")
            + (f", {passes} thermostat passes" if passes is not None else ""))


def by_variant(runs):
    """The runs grouped by :func:`variant`, the groups in one fixed order: {key: [runs]}."""
    return {key: [r for r in runs if variant(r) == key] for key in sorted({variant(r) for r in runs}, key=str)}


def combined(runs):
    """Per variant (:func:`variant`): the mean centre-of-mass D (Yeh–Hummer corrected) over its runs,
    weighted by their sampled time, with two errors, nm²/ps: the standard error from the spread of the
    runs' D (independent runs: the error the verdict uses; None for a single run), and the standard
    error from the spread of all the runs' 400 ps blocks (adjacent blocks share slow polymer motion)."""
    pooled = {}
    for key, members in by_variant(runs).items():
        d = np.array([result["com_D_corrected_nm2_per_ps"] for result in members])
        weights = np.array([result["sampled_ps"] for result in members])
        blocks = np.concatenate([result["com_D_blocks_nm2_per_ps"] for result in members
                                 if "com_D_blocks_nm2_per_ps" in result] or [[np.nan]])
        pooled[label(key)] = {
            "kind": key[0], "follow_interval": key[1], "integrator": key[2], "buffer_net_force_removed": key[3],
            "buffer_width_nm": key[4], "buffer_motion_correction_ps": key[5], "com_tether_kJ_per_mol_nm2": key[6],
            "atomistic_radius_nm": key[7], "buffer_motion_correction_shape": key[8], "buffer_core_reach_nm": key[9],
            "buffer_force_table_sha256": key[10],
            "runs": len(members), "seeds": [r["seed"] for r in members],
            "sampled_ps": float(weights.sum()),
            "com_D_corrected_nm2_per_ps": float(weights @ d / weights.sum()),
            "com_D_error_over_runs": float(d.std(ddof=1) / np.sqrt(len(d))) if len(d) > 1 else None,
            "com_D_error_over_blocks": float(blocks.std(ddof=1) / np.sqrt(len(blocks))) if len(blocks) > 1 else None,
            "blocks": int(np.isfinite(blocks).sum()),
            "radius_of_gyration_nm": float(np.mean([r["radius_of_gyration_nm"] for r in members])),
            "mean_square_end_to_end_nm2": float(np.mean([r["mean_square_end_to_end_nm2"] for r in members])),
        }
    return pooled


def refitted(runs, fit):
    """Per variant: the runs' D_com (Yeh–Hummer corrected, nm²/ps) refitted from their stored MSDs over
    the lags ``fit`` (ps; within the lags each run stored), its mean and the standard error over runs."""
    out = {}
    for key, members in by_variant(runs).items():
        d = []
        for result in members:
            if "com_msd_nm2" in result:
                lags, msd = np.array(result["com_msd_lags_ps"]), np.array(result["com_msd_nm2"])
                inside = (lags >= fit[0] - 1e-9) & (lags <= fit[1] + 1e-9)
                if inside.sum() >= 2:
                    d.append(np.polyfit(lags[inside], msd[inside], 1)[0] / 6 + result["yeh_hummer_correction_nm2_per_ps"])
        if d:
            out[label(key)] = {"fit_ps": list(fit), "runs": len(d), "com_D_corrected_nm2_per_ps": float(np.mean(d)),
                               "com_D_error_over_runs": float(np.std(d, ddof=1) / np.sqrt(len(d))) if len(d) > 1 else None}
    return out


def earlier_runs(path):
    """The runs in an existing result file (none when it is not there)."""
    if not os.path.exists(path):
        return []
    with open(path) as stream:
        return json.load(stream)["runs"]


def write(runs, path):
    with replacing(path), open(path + ".part", "w") as stream:
        json.dump({"combined": combined(runs), "runs": runs}, stream, indent=1)
    os.replace(path + ".part", path)
