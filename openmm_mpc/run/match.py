"""Matching MPC parameters to target transport coefficients, and writing the matched scene.

:func:`match_scene` is what ``python -m openmm_mpc match`` does: the cell size, collision
interval and rotation angle whose D and η equal the targets at the scene's density,
temperature, mass and time step (analytic D, or the D measured in pure-MPC runs).
"""

import json

from openmm import unit

from openmm_mpc.physics.collision import SRDCollision
from openmm_mpc.run.output import log
from openmm_mpc.run.progress import Progress
from openmm_mpc.scene.scene import PeriodicBox
from openmm_mpc.transport.matching import match_mpc_to_targets

#: Most pure-MPC runs of ``match --measured`` (each corrects the D target once).
MEASURED_CORRECTIONS = 5


def matched_parameters(scene, target_diffusion, target_viscosity, min_particles_per_cell=5.0, tolerance=0.02,
                       free_cell_size=False, measured=False, measured_tolerance=0.03):
    """MPC parameters whose D and η equal the targets.

    Parameters
    ----------
    scene : Scene
        Gives the density, temperature, mass, time step and (unless ``free_cell_size``) the box.
    target_diffusion : float
        Target self-diffusion coefficient D, nm²/ps.
    target_viscosity : float
        Target shear viscosity η, Pa s.
    min_particles_per_cell : float
        Fewest mean particles per cell accepted (default 5).
    tolerance : float
        Largest relative miss of the analytic D or η (default 0.02).
    free_cell_size : bool
        Do not require the cell size to divide the box (default False).
    measured : bool
        Match the D measured in pure-MPC runs instead of the analytic one (default False): the D
        target is corrected run by run until the measured D is within ``measured_tolerance``.
    measured_tolerance : float
        Accepted relative miss of the measured D (default 0.03).

    Returns
    -------
    matched : MatchedMPC
    data : dict
        ``matched.to_json()``; with ``measured``, ``D_nm2_per_ps`` is the measured D, the analytic
        one is ``D_analytic_nm2_per_ps``.
    """
    options = dict(box_lengths=None if free_cell_size else scene.box.lengths,
                   min_particles_per_cell=min_particles_per_cell, tolerance=tolerance)
    target_eta = target_viscosity * unit.pascal * unit.second
    if not measured:
        matched = match_mpc_to_targets(scene.state.number_density, scene.state.temperature, scene.lennard_jones.mass,
                                       scene.run.time_step, diffusion=target_diffusion, shear_viscosity=target_eta,
                                       **options)
        return matched, matched.to_json()
    from openmm_mpc.transport.campaigns.calibration import match_mpc_to_measured

    runs = Progress(MEASURED_CORRECTIONS, "match --measured: pure-MPC run", min_interval=0.0)

    def progress(row):
        runs.advance(note=f"D goal {row['D_goal_nm2_per_ps']:.5g}, {row['collision_interval_steps']} steps, alpha "
                          f"{row['rotation_angle_deg']:.4g} deg -> measured D {row['D_measured_nm2_per_ps']:.5g} "
                          "nm^2/ps")
    matched, measured_mpc, _ = match_mpc_to_measured(scene, target_diffusion, target_eta,
                                                     measured_tolerance=measured_tolerance, progress=progress,
                                                     max_iterations=MEASURED_CORRECTIONS, **options)
    data = matched.to_json()
    data.update({"D_analytic_nm2_per_ps": data["D_nm2_per_ps"], "D_nm2_per_ps": float(measured_mpc.diffusion),
                 "D_source": "measured (pure MPC, Green-Kubo + Yeh-Hummer)",
                 "D_measured_error": measured_mpc.diffusion_periodic_error})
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
    """
    matched, data = matched_parameters(scene, target_diffusion, target_viscosity, **options)
    print_match(data, as_json)
    if write_scene:
        written = matched_scene(scene, matched)
        written.to_toml(write_scene)
        if written.box.lengths != scene.box.lengths:
            log(f"box rounded to whole cells: {list(written.box.lengths)} nm")
    return data
