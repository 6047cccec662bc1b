"""The figures of a run: the profiles of ``run`` (profiles.png) and the iterations of ``equilibrate``.

Each figure is meant to be read without the code: the regions of the slab are shaded (LJ,
buffer, MPC), and the title says what was sampled (run length, number of samples).
"""

import numpy as np

#: Shading of the regions of the slab: (label, colour) by kind.
REGION_STYLE = {"lj": ("LJ (w = 1)", "tab:blue"), "buffer": ("buffer (0 < w < 1)", "tab:orange"),
                "mpc": ("MPC (w = 0)", "tab:green")}


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def region_spans(scene, points=1200):
    """The LJ, buffer and MPC stretches of the geometry's coordinate (x or r) of a position-identity scene.

    Parameters
    ----------
    scene : Scene
    points : int
        Resolution of the classification along the coordinate (default 1200 points over its range).

    Returns
    -------
    list of (start_nm, end_nm, kind)
        Contiguous stretches of the coordinate's range, ``kind`` one of "lj", "buffer", "mpc"; empty when w
        does not follow from position (per-particle identities).
    """
    if scene.identity.per_particle:
        return []
    geometry, box = scene.geometry, scene.box.lengths
    x = np.linspace(0.0, geometry.extent(box), points + 1)
    w = geometry.switching_weight(geometry.points_at(x), box)
    kinds = np.where(w >= 1.0, "lj", np.where(w <= 0.0, "mpc", "buffer"))
    spans, start = [], 0
    for index in range(1, len(x)):
        if kinds[index] != kinds[start] or index == len(x) - 1:
            spans.append((float(x[start]), float(x[index]), str(kinds[start])))
            start = index
    return spans


def shade_regions(axis, spans):
    """Shade ``spans`` (from :func:`region_spans`) on ``axis``, each kind labelled once."""
    labelled = set()
    for start, end, kind in spans:
        label, color = REGION_STYLE[kind]
        axis.axvspan(start, end, color=color, alpha=0.12, lw=0, label=None if kind in labelled else label)
        labelled.add(kind)


def run_description(scene, n_samples=None, start_step=None):
    """One line on what a profile figure averages: steps, simulated time and samples."""
    steps = scene.run.steps
    text = f"{steps} steps of {scene.run.time_step:g} ps ({steps * scene.run.time_step:.4g} ps)"
    if n_samples is not None:
        text += f", {n_samples} samples every {scene.run.report_interval} steps"
        if start_step:
            text += f" from step {start_step}"
    return text


def plot_profiles(path, profiles, scene, n_samples=None, start_step=None):
    """Density, temperature and mean w against the geometry's coordinate (x or r), with the targets
    and the regions shaded, to a PNG.

    Parameters
    ----------
    path : str
        PNG file.
    profiles : dict
        :meth:`openmm_mpc.analysis.reporters.ProfileReporter.profiles`.
    scene : Scene
        The scene run (targets, regions, run length).
    n_samples : int or None
        Profile samples averaged (stated in the title when given).
    start_step : int or None
        First step sampled (stated in the title when given).
    """
    plt = _pyplot()
    geometry, box = scene.geometry, scene.box.lengths
    name = geometry.coordinate_name
    x = profiles[f"{name}_nm"]
    spans = region_spans(scene)
    figure, axes = plt.subplots(3, 1, figsize=(7, 8.4), sharex=True)
    axes[0].errorbar(x, profiles["number_density_nm3"], yerr=profiles["number_density_error"], fmt="o-", ms=3)
    axes[0].axhline(scene.state.number_density, color="k", ls="--", lw=1, label="target")
    axes[0].set_ylabel("number density (nm$^{-3}$)")
    axes[1].errorbar(x, profiles["temperature_K"], yerr=profiles["temperature_error"], fmt="o-", ms=3, color="C3")
    axes[1].axhline(scene.state.temperature, color="k", ls="--", lw=1, label="target")
    axes[1].set_ylabel("temperature (K)")
    fine_x = np.linspace(0.0, geometry.extent(box), 600)
    if not scene.identity.per_particle:  # w follows position: draw it along the coordinate
        axes[2].plot(fine_x, geometry.switching_weight(geometry.points_at(fine_x), box), "k-", lw=1, label=f"w({name})")
    axes[2].plot(x, profiles["mean_weight"], "o", ms=3, color="C2", label="mean w of particles")
    axes[2].set_ylabel("identity w")
    axes[2].set_xlabel(f"{name} (nm)")
    for axis in axes:
        shade_regions(axis, spans)
        axis.set_xlim(0.0, geometry.extent(box))
        axis.legend(loc="best", fontsize=7)
    buffer_note = "with buffer force" if scene.buffer_force_table else "no buffer force"
    figure.suptitle(f"{scene.n_particles} particles, {scene.identity!r}, {buffer_note}\n"
                    f"{run_description(scene, n_samples, start_step)}", fontsize=9)
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)


def plot_iterations(path, iteration, model):
    """Density profile of each iteration and the chosen force table, with the regions shaded, to a PNG.

    Parameters
    ----------
    path : str
        PNG file.
    iteration : ThermodynamicForceIteration
        After :func:`openmm_mpc.buffer.iteration.run_iteration`.
    model : CoupledModel
        Gives the scene and the profile bins.
    """
    plt = _pyplot()

    from openmm_mpc.run.equilibrate import profile_bin_centers

    scene = model.scene
    x = profile_bin_centers(iteration, model)
    spans = region_spans(scene)
    figure, axes = plt.subplots(2, 1, figsize=(7, 7), sharex=True)
    colors = plt.cm.viridis(np.linspace(0, 1, len(iteration.history)))
    for item, color in zip(iteration.history, colors):
        axes[0].plot(x, item.density / scene.state.number_density, color=color, lw=1,
                     label=f"{item.iteration}: {item.max_density_deviation:.3f}")
    axes[0].axhline(1.0, color="k", ls="--", lw=1)
    axes[0].set_ylabel(rf"$\rho({iteration.coordinate})/\rho_0$ (smoothed)")
    axes[0].legend(fontsize=7, ncol=3, title="iteration: max deviation", title_fontsize=7)
    axes[1].plot(iteration.grid, iteration.best.force, "k-", lw=1)
    state = "converged" if iteration.converged else "NOT converged"
    axes[1].set_title(f"table of iteration {iteration.best.iteration} ({state})", fontsize=8)
    axes[1].set_ylabel("F$_{th}$ (kJ mol$^{-1}$ nm$^{-1}$)")
    axes[1].set_xlabel(f"{iteration.coordinate} (nm)")
    for axis in axes:
        shade_regions(axis, spans)
        axis.set_xlim(0.0, scene.geometry.extent(scene.box.lengths))
    axes[1].legend(loc="best", fontsize=7)
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)
