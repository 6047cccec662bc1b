"""Running a scene: the simulation, its reporters, checkpoints, resume, the outputs and the summary.

:func:`run_scene` is what ``python -m openmm_mpc run`` does. The files of a run directory are
described in docs/outputs.md: ``scene.toml`` (the scene that ran, portable with the directory),
``trajectory.h5``, ``log.csv``, ``final_state.xml``, ``summary.json``, ``profiles.png`` and
``checkpoint.npz``; a run that blows up leaves ``last_good_state.xml`` instead of the final
state and summary.
"""

import os
import shlex
import sys
import time

import openmm

from openmm_mpc.analysis.reporters import ProfileReporter
from openmm_mpc.backends.native import kernels_in as native_kernels_in
from openmm_mpc.model import build_model
from openmm_mpc.run.figures import plot_profiles
from openmm_mpc.run.checkpoint import (check_checkpoint_interval, checkpoint_header, load_checkpoint, save_checkpoint,
                                       step_with_checkpoints)
from openmm_mpc.run.guard import InstabilityError, StabilityGuard
from openmm_mpc.run.log import CSVLogReporter, ProgressReporter
from openmm_mpc.run.output import log, write_atomically, write_json
from openmm_mpc.run.record import (FINAL_STATE_FILE, LAST_GOOD_STATE_FILE, LOG_FILE, PROFILES_FIGURE, SCENE_FILE,
                                   SUMMARY_FILE, TRAJECTORY_FILE, RunDirectoryError, check_resumable,
                                   prepare_run_directory, run_identity, write_scene_record)
from openmm_mpc.run.signals import RunInterrupted, SignalStop, StopRequested
from openmm_mpc.run.summary import summarise
from openmm_mpc.run.trajectory import open_trajectory
from openmm_mpc.scene.scene import Scene

__all__ = ["run_scene", "RunDirectoryError", "RunInterrupted", "load_scene", "resumed_scene_file"]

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


def resume_command(out, steps):
    """The command line that continues the run in ``out`` to ``steps`` steps in total."""
    return f"openmm-mpc run --resume {shlex.quote(out)} --steps {steps}"


def run_scene(scene, out, checkpoint_every=None, resume=False, overwrite=False):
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
        (default): only at the end (a resume takes the interval of the run it continues). A
        checkpoint is written at the end of every run, stopped or finished, so any run can be
        extended.
    resume : bool
        Continue the run whose checkpoint is in ``out`` (default False: start at step 0). The
        checkpoint, trajectory and summary must carry the run identity of ``scene`` and the
        checkpoint must not be past ``run.steps``; the trajectory and log are cut back to the
        checkpoint's step and appended to.
    overwrite : bool
        A new run into a directory holding another run's files removes those files first
        (default False: :class:`RunDirectoryError`).

    Returns
    -------
    dict
        The summary written to ``summary.json`` (see :func:`openmm_mpc.run.summary.summarise` and
        docs/outputs.md), with ``steps`` the step reached, ``resumed_from_step`` (None for a
        fresh run) and ``profile_start_step``.

    Raises
    ------
    RunDirectoryError
        A new run into a directory holding another run's results, without ``overwrite``.
    RunInterrupted
        On SIGINT or SIGTERM: the run stopped at the next step boundary after writing its
        summary (``"interrupted": true``), final state and checkpoint; it carries the resume
        command and the exit code (130, 143).
    InstabilityError
        If the guard or OpenMM stops a blow-up; ``out/last_good_state.xml`` then holds the last
        state that passed the guard's checks, when there was one.
    ValueError
        On a bad ``checkpoint_every`` or a missing, foreign or later checkpoint (nothing is
        written then).
    """
    check_checkpoint_interval(checkpoint_every)  # before anything is written
    identity = run_identity(scene)
    steps = scene.run.steps
    if resume:
        header = checkpoint_header(out)
        check_resumable(out, identity, header["run_id"])
        if header["step"] > steps:
            raise ValueError(f"resume: the checkpoint in {out} holds step {header['step']}, past the {steps} steps "
                             f"asked for; a resume never goes back: ask for --steps {header['step']} or more")
        checkpoint_every = checkpoint_every or header["checkpoint_every"]
    with SignalStop() as stop:
        model = build_model(scene)
        # The CPU threads come from scene.execution; the region_change's reporter is attached here too,
        # before a resume restores the region, so that it starts from the scene's.
        simulation = model.create_simulation()
        if not resume:
            prepare_run_directory(out, overwrite, keep=[scene.buffer_force_table])
        write_scene_record(scene.replace(backend=model.backend), out)  # what ran, not "auto"
        return _run(scene, model, simulation, out, identity, checkpoint_every, resume, stop)


def _run(scene, model, simulation, out, identity, checkpoint_every, resume, stop):
    """The stepping and the outputs of :func:`run_scene`, with the signal handlers of ``stop`` in place."""
    steps = scene.run.steps
    interval = scene.run.report_interval
    profile_start = profile_start_step(steps)
    profiles = ProfileReporter(model, interval, start_step=profile_start)
    start_step = load_checkpoint(out, model, simulation, profiles) if resume else 0
    trajectory = open_trajectory(os.path.join(out, TRAJECTORY_FILE), interval, start_step, run_id=identity)
    progress_interval = max(1, steps // PROGRESS_LINES)
    progress = ProgressReporter(sys.stderr, progress_interval, step=True, time=True, temperature=True,
                                     speed=True, remainingTime=True, totalSteps=steps, separator="  ")
    csv_log = CSVLogReporter(os.path.join(out, LOG_FILE), progress_interval, start_step)
    guard = StabilityGuard(model, interval=min(interval, GUARD_INTERVAL))
    simulation.reporters += [guard, trajectory, profiles, progress, csv_log, stop.reporter]  # stop.reporter last
    kernels = "; ".join(f"{name}: {kernel}" for name, kernel in native_kernels_in(simulation.context).items())
    log(f"{model.n_particles} particles, backend {model.backend}, platform "
        f"{simulation.context.getPlatform().getName()}, steps {start_step} to {steps} -> {out}"
        + (f" (kernels: {kernels})" if kernels else ""))

    def save():
        save_checkpoint(out, model, simulation, profiles, run_id=identity, interval=checkpoint_every)

    if not resume:
        save()  # step 0: a run killed before its first interval can be resumed too
    initial = simulation.context.getState(getVelocities=True)
    start = time.perf_counter()
    signum = None
    try:
        step_with_checkpoints(simulation, steps, checkpoint_every, save)
    except StopRequested as request:
        signum = request.args[0]
    except (InstabilityError, openmm.OpenMMException) as error:
        saved = guard.write_last_good_state(os.path.join(out, LAST_GOOD_STATE_FILE))
        raise InstabilityError(f"{error}" + (f" (written to {out}/{LAST_GOOD_STATE_FILE})" if saved else "")) from None
    finally:
        wall = time.perf_counter() - start
        trajectory.close()
        csv_log.close()
    save()  # at the end of every run: a finished or stopped run can be extended
    final = simulation.context.getState(getPositions=True, getVelocities=True, getEnergy=True)
    write_atomically(os.path.join(out, FINAL_STATE_FILE), openmm.XmlSerializer.serialize(final))
    summary = summarise(model, simulation, profiles, initial, final, wall, simulation.currentStep - start_step)
    summary.update({"run_id": identity, "interrupted": signum is not None, "steps": simulation.currentStep,
                    "steps_requested": steps, "resumed_from_step": start_step if resume else None,
                    "profile_start_step": profile_start})
    write_json(os.path.join(out, SUMMARY_FILE), summary)
    if profiles.n_samples:
        plot_profiles(os.path.join(out, PROFILES_FIGURE), profiles.profiles(), scene, n_samples=profiles.n_samples,
                      start_step=profile_start)
    if signum is not None:
        command = resume_command(out, steps)
        log(f"stopped at step {simulation.currentStep}; summary, final state and checkpoint written; "
            f"resume with: {command}")
        raise RunInterrupted(signum, command)
    if summary["max_density_deviation_fraction"] is not None:
        log(f"{summary['steps_per_second'] or 0:.1f} steps/s; max density deviation "
            f"{summary['max_density_deviation_fraction']:.3f}, max temperature deviation "
            f"{summary['max_temperature_deviation_fraction']:.3f}")
    return summary
