"""Matching MPC parameters to target transport coefficients, and writing the matched scene.

:func:`match_scene` is what ``python -m openmm_mpc match`` does: the cell size, collision
interval and rotation angle whose D and η equal the targets at the scene's density,
temperature, mass and time step: the SRD formulas, or (``--measured``) the D and η measured in
pure-MPC runs.
"""

import json
import time

from openmm import unit

from openmm_mpc._units import PASCAL_SECOND_PER_MD_VISCOSITY, require_positive

from openmm_mpc.physics.collision import SRDCollision
from openmm_mpc.run.equilibrate import NotConverged
from openmm_mpc.run.output import log
from openmm_mpc.run.progress import Progress
from openmm_mpc.scene.scene import PeriodicBox
from openmm_mpc.transport.matching import match_mpc_to_targets

#: Most confirmation runs of ``match --measured`` (each measures D and η of one set and corrects the model).
MEASURED_RUNS = 3


def matched_parameters(scene, target_diffusion, target_viscosity, min_particles_per_cell=None, tolerance=0.02,
                       free_cell_size=False, measured=False, measured_tolerance=0.03):
    """MPC parameters whose D and η equal the targets: analytic, or measured.

    Parameters
    ----------
    scene : Scene
        Gives the density, temperature, mass, time step and (unless ``free_cell_size``) the box.
    target_diffusion : float
        Target self-diffusion coefficient D, nm²/ps.
    target_viscosity : float
        Target shear viscosity η, Pa s.
    min_particles_per_cell : float or None
        Fewest mean particles per cell accepted; None (default): 5 for the analytic match, 3 with
        ``measured`` (where the model, not the formula, is trusted).
    tolerance : float
        Largest relative miss of the analytic D or η (default 0.02); not used with ``measured``.
    free_cell_size : bool
        Do not require the cell size to divide the box (default False).
    measured : bool
        Match the *measured* D and η (default False): search with the model of the measured D
        (:mod:`openmm_mpc.transport.diffusion_model`), confirm by pure-MPC runs (η by periodic
        forcing, D by Green–Kubo + Yeh–Hummer), correct the model from each run
        (:func:`openmm_mpc.transport.campaigns.confirm.match_mpc_to_measured`); at most
        :data:`MEASURED_RUNS` runs.
    measured_tolerance : float
        Accepted relative miss of each measured value (default 0.03).

    Returns
    -------
    matched : MatchedParameters
    data : dict
        ``matched.to_json()``; with ``measured``, ``D_nm2_per_ps`` and ``eta_Pa_s`` are the measured
        values (with ``D_measured_error``, ``eta_measured_error_Pa_s``, ``D_within_tolerance``,
        ``eta_within_tolerance``), the model's are ``D_model_nm2_per_ps`` and ``eta_model_Pa_s``;
        ``confirmation_history`` lists every run (parameters, model and measured values).
    """
    if min_particles_per_cell is None:
        min_particles_per_cell = 3.0 if measured else 5.0
    options = dict(box_lengths=None if free_cell_size else scene.box.lengths,
                   min_particles_per_cell=min_particles_per_cell, tolerance=tolerance)
    target_eta = target_viscosity * unit.pascal * unit.second
    if not measured:
        matched = match_mpc_to_targets(scene.state.number_density, scene.state.temperature, scene.lennard_jones.mass,
                                       scene.run.time_step, diffusion=target_diffusion, shear_viscosity=target_eta,
                                       **options)
        return matched, matched.to_json()
    from openmm_mpc.transport.campaigns.confirm import NotMatched, match_mpc_to_measured

    measured_tolerance = require_positive(measured_tolerance, "measured_tolerance")
    runs = Progress(MEASURED_RUNS, "match --measured: confirmation run", min_interval=0.0)

    def progress(row):
        runs.advance(note=f"a {row['cell_size_nm']:.4g} nm, {row['collision_interval_steps']} steps, alpha "
                          f"{row['rotation_angle_deg']:.4g} deg -> measured D {row['D_measured_miss']:+.1%}, "
                          f"eta {row['eta_measured_miss']:+.1%}")
    start = time.perf_counter()
    try:
        matched, measured_mpc, history = match_mpc_to_measured(scene, target_diffusion, target_eta,
                                                               measured_tolerance=measured_tolerance,
                                                               progress=progress, max_iterations=MEASURED_RUNS,
                                                               **options)
    except NotMatched as error:
        matched, measured_mpc, history = error.closest
    d_miss = measured_mpc.diffusion / matched.target_diffusion - 1
    eta_miss = measured_mpc.shear_viscosity / matched.target_shear_viscosity - 1
    data = matched.to_json()
    data.update({"D_model_nm2_per_ps": data["D_nm2_per_ps"], "eta_model_Pa_s": data["eta_Pa_s"],
                 "D_nm2_per_ps": measured_mpc.diffusion, "D_measured_error": measured_mpc.diffusion_error,
                 "D_within_tolerance": bool(abs(d_miss) <= measured_tolerance),
                 "eta_Pa_s": measured_mpc.shear_viscosity * PASCAL_SECOND_PER_MD_VISCOSITY,
                 "eta_measured_error_Pa_s": measured_mpc.shear_viscosity_error * PASCAL_SECOND_PER_MD_VISCOSITY,
                 "eta_within_tolerance": bool(abs(eta_miss) <= measured_tolerance),
                 "measured_tolerance": measured_tolerance,
                 "D_source": "measured (pure MPC, Green-Kubo + Yeh-Hummer with the measured eta)",
                 "eta_source": "measured (pure MPC, periodic forcing)",
                 "relative_error": float(max(abs(d_miss), abs(eta_miss))),
                 "confirmation_runs": len(history), "wall_seconds": time.perf_counter() - start,
                 "confirmation_history": history})
    return matched, data


def matched_scene(scene, matched):
    """``scene`` with the matched collision and its box rounded to whole cells of the matched size (nm)."""
    a = matched.cell_size
    lengths = [max(1, round(length / a)) * a for length in scene.box.lengths]
    collision = SRDCollision(a, matched.collision_interval, matched.rotation_angle * unit.radian,
                             scene.collision.thermostat)
    return scene.replace(box=PeriodicBox(*lengths), collision=collision)


def print_match(data, as_json=False):
    """Print the matched parameters to standard output: one JSON object, or one ``key value`` line each."""
    if as_json:
        print(json.dumps(data))
        return
    for key, value in data.items():
        if isinstance(value, list):
            print(f"{key:28s} {len(value)} rows (--json gives them)")
        else:
            print(f"{key:28s} {value:.6g}" if isinstance(value, float) else f"{key:28s} {value}")


def match_scene(scene, target_diffusion, target_viscosity, as_json=False, write_scene=None, **options):
    """Match, print the parameters and optionally write the matched scene.

    Parameters
    ----------
    scene : Scene
    target_diffusion : float
        nm²/ps.
    target_viscosity : float
        Pa s.
    as_json : bool
        Print one JSON object (default False: a table).
    write_scene : str or None
        Scene TOML file to write with the matched parameters (default None: none).
    **options
        The keyword arguments of :func:`matched_parameters`.

    Returns
    -------
    dict
        What was printed.

    Raises
    ------
    NotConverged
        With ``measured``, after printing (and writing) the closest set, when its measured D or η
        misses the targets by more than ``measured_tolerance``.
    """
    matched, data = matched_parameters(scene, target_diffusion, target_viscosity, **options)
    print_match(data, as_json)
    if write_scene:
        written = matched_scene(scene, matched)
        written.to_toml(write_scene)
        if written.box.lengths != scene.box.lengths:
            log(f"box rounded to whole cells: {list(written.box.lengths)} nm")
    if options.get("measured") and not (data["D_within_tolerance"] and data["eta_within_tolerance"]):
        raise NotConverged(f"measured_tolerance: the closest set (printed) misses the targets by "
                           f"{data['relative_error']:.1%} (> {data['measured_tolerance']:.0%}) after "
                           f"{data['confirmation_runs']} runs", data)
    return data
