"""Running a scene: the simulation, its reporters, checkpoints, resume, the outputs and the summary.

:func:`run_scene` is what ``python -m openmm_mpc run`` does. An output directory holds
``scene.toml`` (the scene run), ``trajectory.h5``, ``final_state.xml``, ``summary.json``,
``profiles.png`` and, with checkpoints, ``checkpoint.chk`` and ``checkpoint_state.npz``; a run
that blows up leaves ``last_good_state.xml`` instead of the final state and summary.
"""

import os
import sys
import time

import openmm
from openmm import app

from openmm_mpc.analysis.reporters import ProfileReporter
from openmm_mpc.model import build_model
from openmm_mpc.run.checkpoint import check_checkpoint_interval, load_checkpoint, save_checkpoint, step_with_checkpoints
from openmm_mpc.run.guard import InstabilityError, StabilityGuard
from openmm_mpc.run.output import log, plot_profiles, write_atomically, write_json
from openmm_mpc.run.summary import summarise
from openmm_mpc.run.trajectory import open_trajectory
from openmm_mpc.scene.scene import Scene

SCENE_FILE = "scene.toml"
# Checks of the guard at most this many steps apart, however sparse the frames.
GUARD_INTERVAL = 100
# Progress lines over a whole run.
PROGRESS_LINES = 20


def load_scene(config=None, with_buffer_force=False):
    """The scene of a TOML file, or the built-in default.

    Parameters
    ----------
    config : str or None
        Scene TOML file; None (default): the built-in default scene.
    with_buffer_force : bool
        With no ``config``: take the default with its shipped buffer-force table (default False).
    """
    if config:
        return Scene.from_toml(config)
    return Scene.default_with_buffer_force() if with_buffer_force else Scene.default()


def resumed_scene_file(directory):
    """The ``scene.toml`` of the run in ``directory``, to resume it; ValueError if there is none."""
    path = os.path.join(directory, SCENE_FILE)
    if not os.path.isfile(path):
        raise ValueError(f"resume: {path} does not exist")
    return path


def profile_start_step(steps):
    """First step the profiles sample in a run of ``steps`` MD steps (the equilibration is skipped)."""
    return steps // 5  # the first fifth: the starting lattice melts and the buffers fill


def run_scene(scene, out, checkpoint_every=None, resume=False):
    """Run ``scene`` to ``scene.run.steps`` steps in total and write its outputs into ``out``.

    Parameters
    ----------
    scene : Scene
        What to run; ``run.steps`` is the total step count, ``run.report_interval`` the steps
        between trajectory frames and profile samples.
    out : str
        Output directory (created if missing).
    checkpoint_every : int or None
        Write a checkpoint into ``out`` at every multiple of this many steps; None or 0
        (default): none.
    resume : bool
        Continue the run whose checkpoint is in ``out`` (default False: start at step 0). The
        trajectory is cut back to the checkpoint's step and appended to.

    Returns
    -------
    dict
        The summary written to ``summary.json`` (see :func:`openmm_mpc.run.summary.summarise`),
        with ``steps`` the total, ``resumed_from_step`` (None for a fresh run) and
        ``profile_start_step``.

    Raises
    ------
    InstabilityError
        If the guard or OpenMM stops a blow-up; ``out/last_good_state.xml`` then holds the last
        state that passed the guard's checks, when there was one.
    ValueError
        On a bad ``checkpoint_every`` or a missing or inconsistent checkpoint.
    """
    check_checkpoint_interval(checkpoint_every)  # before anything is written
    os.makedirs(out, exist_ok=True)
    scene.to_toml(os.path.join(out, SCENE_FILE))
    model = build_model(scene)
    simulation = model.create_simulation()  # the CPU threads come from scene.execution

    steps = scene.run.steps
    interval = scene.run.report_interval
    profile_start = profile_start_step(steps)
    profiles = ProfileReporter(model, interval, start_step=profile_start)
    start_step = load_checkpoint(out, model, simulation, profiles) if resume else 0
    trajectory = open_trajectory(os.path.join(out, "trajectory.h5"), interval, start_step)
    progress = app.StateDataReporter(sys.stderr, max(1, steps // PROGRESS_LINES), step=True, time=True,
                                     temperature=True, speed=True, remainingTime=True, totalSteps=steps,
                                     separator="  ")
    guard = StabilityGuard(model, interval=min(interval, GUARD_INTERVAL))
    simulation.reporters += [guard, trajectory, profiles, progress]
    log(f"{scene.n_particles} particles, backend {model.backend}, platform "
        f"{simulation.context.getPlatform().getName()}, steps {start_step} to {steps} -> {out}")

    initial = simulation.context.getState(getVelocities=True)
    start = time.perf_counter()
    try:
        step_with_checkpoints(simulation, steps, checkpoint_every,
                              lambda: save_checkpoint(out, model, simulation, profiles))
    except (InstabilityError, openmm.OpenMMException) as error:
        trajectory.close()
        saved = guard.write_last_good_state(os.path.join(out, "last_good_state.xml"))
        raise InstabilityError(f"{error}" + (f" (written to {out}/last_good_state.xml)" if saved else "")) from None
    wall = time.perf_counter() - start
    trajectory.close()

    final = simulation.context.getState(getPositions=True, getVelocities=True, getEnergy=True)
    write_atomically(os.path.join(out, "final_state.xml"), openmm.XmlSerializer.serialize(final))
    summary = summarise(model, simulation, profiles, initial, final, wall, max(0, steps - start_step))
    summary.update({"steps": steps, "resumed_from_step": start_step if resume else None,
                    "profile_start_step": profile_start})
    write_json(os.path.join(out, "summary.json"), summary)
    if profiles.n_samples:
        plot_profiles(os.path.join(out, "profiles.png"), profiles.profiles(), scene)
    if summary["max_density_deviation"] is not None:
        log(f"{summary['steps_per_second']:.1f} steps/s; max density deviation "
            f"{summary['max_density_deviation']:.3f}, max temperature deviation "
            f"{summary['max_temperature_deviation']:.3f}")
    return summary
