"""Writing run outputs: atomic files, the summary, the profile figure."""

import json
import os
import tempfile

import numpy as np


def write_atomically(path, text):
    """Write ``text`` to ``path`` through a temporary file and a rename: never half a file."""
    directory = os.path.dirname(os.path.abspath(path))
    handle, temporary = tempfile.mkstemp(dir=directory, prefix=".tmp-")
    try:
        with os.fdopen(handle, "w") as stream:
            stream.write(text)
        os.replace(temporary, path)
    except BaseException:
        if os.path.exists(temporary):
            os.unlink(temporary)
        raise


def write_json(path, data):
    write_atomically(path, json.dumps(data, indent=2, default=_jsonable) + "\n")


def _jsonable(value):
    if isinstance(value, np.ndarray):
        return [None if not np.isfinite(item) else float(item) for item in value.ravel()]
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


def plot_profiles(path, profiles, scene):
    """Density, temperature and mean w against the geometry's coordinate (x or r), with the targets, to a PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    name = scene.geometry.coordinate_name
    x = profiles[f"{name}_nm"]
    figure, axes = plt.subplots(3, 1, figsize=(7, 8), sharex=True)
    axes[0].errorbar(x, profiles["number_density_nm3"], yerr=profiles["number_density_error"], fmt="o-", ms=3)
    axes[0].axhline(scene.state.number_density, color="k", ls="--", lw=1, label="target")
    axes[0].set_ylabel("number density (nm$^{-3}$)")
    axes[1].errorbar(x, profiles["temperature_K"], yerr=profiles["temperature_error"], fmt="o-", ms=3, color="C3")
    axes[1].axhline(scene.state.temperature, color="k", ls="--", lw=1, label="target")
    axes[1].set_ylabel("temperature (K)")
    fine_x = np.linspace(0.0, scene.geometry.extent(scene.box.lengths), 600)
    if not scene.identity.per_particle:  # w follows position: draw it along the coordinate
        axes[2].plot(fine_x, scene.geometry.switching_weight(scene.geometry.points_at(fine_x), scene.box.lengths),
                     "k-", lw=1, label=f"w({name})")
    axes[2].plot(x, profiles["mean_weight"], "o", ms=3, color="C2", label="mean w of particles")
    axes[2].set_ylabel("identity w")
    axes[2].set_xlabel(f"{name} (nm)")
    for axis in axes:
        axis.legend(loc="best", fontsize=8)
    figure.suptitle(f"{scene.n_particles} particles, {scene.identity!r}")
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)


def plot_iterations(path, iteration, model):
    """Density profile of each iteration and the final force table, to a PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from openmm_mpc.analysis.reporters import ProfileReporter

    scene = model.scene
    x = ProfileReporter(model, 1).bin_centers
    figure, axes = plt.subplots(2, 1, figsize=(7, 7), sharex=True)
    colors = plt.cm.viridis(np.linspace(0, 1, len(iteration.history)))
    for item, color in zip(iteration.history, colors):
        axes[0].plot(x, item.density / scene.state.number_density, color=color, lw=1,
                     label=f"{item.iteration}: {item.max_density_deviation:.3f}")
    axes[0].axhline(1.0, color="k", ls="--", lw=1)
    axes[0].set_ylabel(r"$\rho(x)/\rho_0$ (smoothed)")
    axes[0].legend(fontsize=7, ncol=3, title="iteration: max deviation", title_fontsize=7)
    axes[1].plot(iteration.grid, iteration.best.force, "k-", lw=1)
    axes[1].set_title(f"table of iteration {iteration.best.iteration}", fontsize=8)
    axes[1].set_ylabel("F$_{th}$ (kJ mol$^{-1}$ nm$^{-1}$)")
    axes[1].set_xlabel("x (nm)")
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)


def log(message):
    """Print one ``openmm-mpc: …`` line to standard error (where the progress goes, away from results)."""
    import sys

    print(f"openmm-mpc: {message}", file=sys.stderr, flush=True)
