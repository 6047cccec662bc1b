"""Checkpoints of a coupled run: the OpenMM checkpoint plus everything openmm-mpc keeps itself.

A checkpoint is one file, ``checkpoint.npz``, written atomically (a temporary file renamed): the
OpenMM checkpoint of the Context (positions, velocities, step count, box) as bytes, the driver's
per-particle w and collision count, the region as it is at that step (it may have been moved or
resized since the run started), the buffer-force table (and the region velocity its motion
correction uses), the profile reporter's accumulators, the
run identity and the checkpoint interval. One file, one rename: a run killed at any moment
leaves the previous checkpoint or the new one, never a mix. Collisions and identity updates are
keyed on the step count, so a restart continues the same trajectory (bit for bit on the
Reference platform).

A checkpoint is not a reporter: :func:`step_with_checkpoints` steps the simulation to each
checkpoint step and writes it after ``Simulation.step`` has returned, when every reporter due at
that step (the coupling driver's collision and identity update included) has run.
"""

import io
import json
import os
import warnings

import numpy as np

from openmm_mpc.run.output import write_atomically
from openmm_mpc.run.record import CHECKPOINT_FILE


def save_checkpoint(directory, model, simulation, profiles=None, run_id=None, interval=None):
    """Write a checkpoint of ``simulation`` (built from ``model``) into ``directory`` atomically.

    Parameters
    ----------
    directory : str
    model : CoupledModel
    simulation : openmm.app.Simulation
    profiles : ProfileReporter or None
        Its accumulators are kept (default None: none).
    run_id : str or None
        The run identity (:func:`openmm_mpc.run.record.run_identity`) to record.
    interval : int or None
        The run's checkpoint interval, taken again by a resume that names none.
    """
    arrays = {"step": np.array(simulation.currentStep),
              "openmm_checkpoint": np.frombuffer(simulation.context.createCheckpoint(), dtype=np.uint8),
              "run_id": np.array(run_id or ""), "checkpoint_every": np.array(interval or 0),
              "geometry": np.array(json.dumps(model.scene.geometry.to_dict()))}
    if model.driver is not None:
        arrays["weights"] = model.driver.weights
        arrays["collision_count"] = np.array(model.driver.collision_count)
    table = model.buffer_force
    if table is not None:
        arrays["buffer_table"] = table.table
        if table.motion_correction_time != 0.0:  # the velocity the correction uses, and the move it is from
            arrays["region_velocity"] = np.asarray(table.region_velocity, dtype=float)
            arrays["region_moved_at_step"] = np.array(-1 if table.moved_at_step is None else table.moved_at_step)
    if profiles is not None and profiles.n_samples:
        arrays["profile_counts"] = np.array(profiles.counts)
        arrays["profile_twice_kinetic"] = np.array(profiles.twice_kinetic)
        arrays["profile_weight_sums"] = np.array(profiles.weight_sums)
    buffer = io.BytesIO()
    np.savez(buffer, **arrays)
    write_atomically(os.path.join(directory, CHECKPOINT_FILE), buffer.getvalue(), mode="wb")


def _existing_checkpoint(directory):
    """The checkpoint file of ``directory``; ValueError naming it if there is none."""
    path = os.path.join(directory, CHECKPOINT_FILE)
    if not os.path.isfile(path):
        raise ValueError(f"resume: no checkpoint file {path}; a run writes one at its start, so this directory "
                         f"holds no started run: start one (with --overwrite if it holds files of a run)")
    return path


def checkpoint_header(directory):
    """The step, run identity and checkpoint interval of the checkpoint in ``directory``.

    Returns
    -------
    dict
        ``step`` (int), ``run_id`` (str or None), ``checkpoint_every`` (int or None).

    Raises
    ------
    ValueError
        If there is no checkpoint.
    """
    with np.load(_existing_checkpoint(directory)) as arrays:
        return {"step": int(arrays["step"]), "run_id": str(arrays["run_id"]) or None,
                "checkpoint_every": int(arrays["checkpoint_every"]) or None}


def load_checkpoint(directory, model, simulation, profiles=None):
    """Restore a checkpoint written by :func:`save_checkpoint` into a fresh simulation of ``model``.

    Returns
    -------
    int
        The step the checkpoint holds.
    """
    with np.load(_existing_checkpoint(directory)) as arrays:
        simulation.context.loadCheckpoint(arrays["openmm_checkpoint"].tobytes())
        if "geometry" in arrays:
            _restore_region(model, simulation, json.loads(str(arrays["geometry"])))
        if model.driver is not None:
            weights = arrays["weights"]
            changed = np.nonzero(weights != model.driver.weights)[0]
            model.driver.weights = weights.copy()
            model.driver.collision_count = int(arrays["collision_count"])
            for sink in model.driver.weight_sinks:
                if changed.size:
                    sink.update(model.driver.weights, changed, simulation.context)
        if model.buffer_force is not None and "buffer_table" in arrays:
            model.buffer_force.set_table(model.buffer_force.grid, arrays["buffer_table"], simulation.context)
        if model.buffer_force is not None and "region_velocity" in arrays:  # after the region's restore, which resets it
            moved = int(arrays["region_moved_at_step"])
            model.buffer_force.set_region_velocity(arrays["region_velocity"], None if moved < 0 else moved,
                                                   simulation.context)
        if profiles is not None and "profile_counts" in arrays:
            profiles.counts = list(arrays["profile_counts"])
            profiles.twice_kinetic = list(arrays["profile_twice_kinetic"])
            profiles.weight_sums = list(arrays["profile_weight_sums"])
    return simulation.currentStep


def _restore_region(model, simulation, data):
    """Give the model the region the checkpoint was written with, where it differs from the scene's."""
    from openmm_mpc.physics.geometry import geometry_from_dict
    from openmm_mpc.run.region import RegionTableWarning, set_region

    geometry = geometry_from_dict(data)
    if geometry != model.scene.geometry:
        with warnings.catch_warnings():  # the checkpoint's own table is restored next
            warnings.simplefilter("ignore", RegionTableWarning)
            set_region(model, simulation, geometry)


def check_checkpoint_interval(interval):
    """ValueError naming ``checkpoint_every`` unless ``interval`` is None, 0 (no checkpoints) or positive."""
    if interval is not None and interval < 0:
        raise ValueError(f"checkpoint_every: must be a positive number of steps, got {interval}")


def step_with_checkpoints(simulation, end_step, interval=None, save=None):
    """Step ``simulation`` to ``end_step``, calling ``save()`` at every multiple of ``interval`` on the way.

    The run is stepped in chunks that end on the checkpoint steps, and ``save`` is called after
    ``simulation.step`` has returned. By then every reporter due at that step has run, the
    coupling driver included, so a checkpoint holds the state after that step's collision and
    identity update: the order comes from the loop, not from how the Simulation groups its
    reporters.

    Parameters
    ----------
    simulation : openmm.app.Simulation
    end_step : int
        The step count to stop at (the total, not a number of steps to take).
    interval : int or None
        MD steps between checkpoints (> 0), counted from step 0 so that a resumed run keeps the
        same checkpoint steps. None or 0 (default): no checkpoints.
    save : callable or None
        Called with no arguments at each checkpoint step (needed with an ``interval``).
    """
    check_checkpoint_interval(interval)
    while simulation.currentStep < end_step:
        step = simulation.currentStep
        target = min(end_step, (step // interval + 1) * interval) if interval else end_step
        simulation.step(target - step)
        if interval and simulation.currentStep % interval == 0:
            save()
