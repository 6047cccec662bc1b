"""Equilibrating the buffer force: iterate it to a flat density and save the table with its record.

:func:`equilibrate_buffer_force` is what ``python -m openmm_mpc equilibrate`` does. The output
directory gets ``thermodynamic_force.csv`` (the table), ``scene.toml`` (the scene with that
table, ready for ``run --config``), ``iterations.json`` and ``thermodynamic_force.png``.

An iteration that does not converge writes no ``scene.toml`` and no ``thermodynamic_force.csv``:
its flattest table, when that is not the all-zero start, goes to
``thermodynamic_force_unconverged.csv``, and :class:`NotConverged` is raised after the record
and the figure are written.
"""

import os

import numpy as np

from openmm_mpc._units import require_int
from openmm_mpc.analysis.reporters import ProfileReporter
from openmm_mpc.buffer.iteration import IterationSettings, profile_bin_width, run_iteration, write_table
from openmm_mpc.model import build_model
from openmm_mpc.run.guard import StabilityGuard
from openmm_mpc.run.figures import plot_iterations
from openmm_mpc.run.output import log, write_json
from openmm_mpc.run.progress import Progress

TABLE_FILE = "thermodynamic_force.csv"
#: Where the flattest table of an iteration that did not converge goes (never named by a scene.toml).
UNCONVERGED_TABLE_FILE = "thermodynamic_force_unconverged.csv"
#: MD steps between the profile samples of one iteration.
SAMPLE_INTERVAL = 20


class NotConverged(RuntimeError):
    """The buffer-force iteration ended above its tolerance; ``iteration`` holds its history."""

    def __init__(self, message, iteration):
        super().__init__(message)
        self.iteration = iteration


def check_equilibrate_options(iterations, equilibration_steps, sampling_steps, tolerance, relaxation, smoothing,
                              edge_taper, compressibility, bin_width=None, taper="force",
                              long_wavelength_compressibility=None, long_wavelength=0.3,
                              atomistic_density_correction=False):
    """ValueError naming the first option out of its range (the options of :func:`equilibrate_buffer_force`),
    before anything is built; the iteration's own options are checked by :class:`IterationSettings`."""
    require_int(iterations, "iterations", minimum=1)
    require_int(equilibration_steps, "equilibration_steps", minimum=0)
    require_int(sampling_steps, "sampling_steps", minimum=SAMPLE_INTERVAL,
                what=f" (the profile is sampled every {SAMPLE_INTERVAL} steps)")
    IterationSettings(compressibility=compressibility, relaxation=relaxation, smoothing=smoothing, tolerance=tolerance,
                      edge_taper=edge_taper, long_wavelength_compressibility=long_wavelength_compressibility,
                      long_wavelength=long_wavelength, taper=taper,
                      atomistic_density_correction=atomistic_density_correction)
    profile_bin_width(bin_width)


def iteration_record(iteration, model, tolerance, relaxation):
    """The content of iterations.json: the settings, the chosen table and every iteration's profile.

    Parameters
    ----------
    iteration : ThermodynamicForceIteration
        After :func:`openmm_mpc.buffer.iteration.run_iteration`.
    model : CoupledModel
        Gives the profile bins (nm).
    tolerance, relaxation : float
        As passed to the iteration (recorded, dimensionless).
    """
    best = iteration.best
    return {
        "converged": iteration.converged, "tolerance": tolerance, "relaxation": relaxation,
        "table_from_iteration": best.iteration, "table_max_density_deviation": best.max_density_deviation,
        "compressibility_nm3_mol_per_kJ": iteration.compressibility, "prefactor": iteration.prefactor,
        "long_wavelength_prefactor": iteration.long_wavelength_prefactor, "taper": iteration.taper_mode,
        "atomistic_density_correction": iteration.atomistic_density_correction,
        f"profile_{iteration.coordinate}_nm": profile_bin_centers(iteration, model),
        f"force_{iteration.coordinate}_nm": iteration.grid,
        "iterations": [{"iteration": item.iteration, "max_density_deviation": item.max_density_deviation,
                        "max_density_deviation_in_buffer": item.max_density_deviation_in_buffer,
                        "density_nm3": item.density, "density_error_nm3": item.density_error,
                        "force_kJ_per_mol_nm": item.force}
                       for item in iteration.history]}


def profile_bin_centers(iteration, model):
    """Centres of the bins of the iteration's profiles, nm (the scene's bins before any iteration)."""
    if iteration.history and iteration.history[0].bin_centers is not None:
        return iteration.history[0].bin_centers
    return ProfileReporter(model, 1).bin_centers


def equilibrate_buffer_force(scene, out, iterations=30, equilibration_steps=500, sampling_steps=6000,
                             tolerance=0.02, relaxation=1.0, smoothing=0.2, edge_taper=0.2, compressibility=None,
                             bin_width=None, taper="force", long_wavelength_compressibility=None,
                             long_wavelength=0.3, atomistic_density_correction=False):
    """Iterate the buffer force of ``scene`` to a flat density and write the table into ``out``.

    Parameters
    ----------
    scene : Scene
        Must have a buffer (position identity, buffer_width > 0).
    out : str
        Output directory (created if missing).
    iterations : int
        Most iterations (default 30).
    equilibration_steps : int
        MD steps after each update before sampling (default 500).
    sampling_steps : int
        MD steps sampled per iteration (default 6000).
    tolerance : float
        Flatness target, max |ρ(x)/ρ₀ − 1| (default 0.02).
    relaxation : float
        Under-relaxation factor in (0, 1] (default 1: the ideal-gas compressibility already
        under-estimates the LJ liquid's stiffness, so the full step does not overshoot).
    smoothing : float
        Gaussian smoothing of the density before differentiating, nm (default 0.2).
    edge_taper : float
        Each update ramps to zero over this distance from the buffer edges, nm (default 0.2).
    compressibility : float or None
        κ_T of the fluid, nm³ mol/kJ; None (default): the ideal gas's 1/(n k_B T).
    bin_width : float or None
        Width of the profile's bins, nm; None (default): the scene's (about σ/2). Bins of σ/2 do not
        see a density alternation of period σ (its central difference vanishes); σ/8 does.
    taper : {"force", "potential"}
        What the edge taper multiplies (:class:`ThermodynamicForceIteration`); default "force".
    long_wavelength_compressibility : float or None
        κ_L, nm³ mol/kJ, the gain of the profile's part smoothed over ``long_wavelength``; None
        (default): the same gain as the rest.
    long_wavelength : float
        Smoothing of that part, nm (default 0.3).
    atomistic_density_correction : bool
        Also correct the atomistic region's mean density (:class:`ThermodynamicForceIteration`);
        default False.

    Returns
    -------
    ThermodynamicForceIteration
        Its ``best`` is the table written.

    Raises
    ------
    ValueError
        An option out of its range (before anything runs).
    NotConverged
        The iteration ended above ``tolerance`` (the record, the figure and a non-zero flattest
        table under :data:`UNCONVERGED_TABLE_FILE` are written; no scene.toml).
    """
    check_equilibrate_options(iterations, equilibration_steps, sampling_steps, tolerance, relaxation, smoothing,
                              edge_taper, compressibility, bin_width, taper, long_wavelength_compressibility,
                              long_wavelength, atomistic_density_correction)
    os.makedirs(out, exist_ok=True)
    model = build_model(scene)
    simulation = model.create_simulation()
    simulation.reporters.append(StabilityGuard(model, interval=100))
    progress = Progress(iterations, "equilibrate: iteration", min_interval=0.0)
    iteration = run_iteration(model, simulation, iterations=iterations, equilibration_steps=equilibration_steps,
                              sampling_steps=sampling_steps, sample_interval=SAMPLE_INTERVAL,
                              progress=lambda line: progress.advance(note=line.partition(": ")[2]),
                              relaxation=relaxation, tolerance=tolerance, compressibility=compressibility,
                              smoothing=smoothing, edge_taper=edge_taper, bin_width=bin_width, taper=taper,
                              long_wavelength_compressibility=long_wavelength_compressibility,
                              long_wavelength=long_wavelength,
                              atomistic_density_correction=atomistic_density_correction)
    # The force measured flattest (the last one when converged): later iterations only add noise.
    best = iteration.best
    write_json(os.path.join(out, "iterations.json"), iteration_record(iteration, model, tolerance, relaxation))
    plot_iterations(os.path.join(out, "thermodynamic_force.png"), iteration, model)
    done = (f"after {len(iteration.history)} iterations; flattest: iteration {best.iteration}, "
            f"max |rho/rho0 - 1| = {best.max_density_deviation:.4f} (tolerance {tolerance})")
    if not iteration.converged:
        kept = ""
        if np.any(np.asarray(best.force) != 0.0):
            write_table(os.path.join(out, UNCONVERGED_TABLE_FILE), iteration.grid, best.force, iteration.coordinate)
            kept = f"; its table is in {os.path.join(out, UNCONVERGED_TABLE_FILE)}"
        raise NotConverged(f"equilibrate: did not converge {done}{kept}; no scene.toml written (more --iterations "
                           "or --sampling-steps, or a larger --tolerance)", iteration)
    table = os.path.join(out, TABLE_FILE)
    write_table(table, iteration.grid, best.force, iteration.coordinate)
    scene.replace(buffer_force_table=table).to_toml(os.path.join(out, "scene.toml"))
    log(f"converged {done}; table in {table}")
    return iteration
