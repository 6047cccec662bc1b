"""Checkpoints of a coupled run: the OpenMM checkpoint plus everything openmm-mpc keeps itself.

A checkpoint is two files written atomically in one directory: ``checkpoint.chk`` (OpenMM's
binary checkpoint: positions, velocities, step count, box) and ``checkpoint_state.npz`` (the
driver's per-particle w and collision count, the buffer-force table, the profile reporter's
accumulators). Collisions and identity updates are keyed on the step count, so a restart
continues the same trajectory (bit for bit on the Reference platform).

A checkpoint is not a reporter: :func:`step_with_checkpoints` steps the simulation to each
checkpoint step and writes it after ``Simulation.step`` has returned, when every reporter due at
that step (the coupling driver's collision and identity update included) has run.
"""

import os

import numpy as np

CHECKPOINT = "checkpoint.chk"
STATE = "checkpoint_state.npz"


def save_checkpoint(directory, model, simulation, profiles=None):
    """Write a checkpoint of ``simulation`` (built from ``model``) into ``directory``."""
    os.makedirs(directory, exist_ok=True)
    chk_tmp = os.path.join(directory, ".tmp-" + CHECKPOINT)
    simulation.saveCheckpoint(chk_tmp)
    arrays = {"step": np.array(simulation.currentStep)}
    if model.driver is not None:
        arrays["weights"] = model.driver.weights
        arrays["collision_count"] = np.array(model.driver.collision_count)
    if model.buffer_force is not None:
        arrays["buffer_table"] = model.buffer_force.table
    if profiles is not None and profiles.n_samples:
        arrays["profile_counts"] = np.array(profiles.counts)
        arrays["profile_twice_kinetic"] = np.array(profiles.twice_kinetic)
        arrays["profile_weight_sums"] = np.array(profiles.weight_sums)
    state_tmp = os.path.join(directory, ".tmp-" + STATE)
    with open(state_tmp, "wb") as stream:
        np.savez(stream, **arrays)
    # Both renames after both writes: a kill leaves the previous pair or the new pair, never a mix
    # of a new OpenMM checkpoint with old openmm-mpc state for long (the step is checked on load).
    os.replace(chk_tmp, os.path.join(directory, CHECKPOINT))
    os.replace(state_tmp, os.path.join(directory, STATE))


def load_checkpoint(directory, model, simulation, profiles=None):
    """Restore a checkpoint written by :func:`save_checkpoint` into a fresh simulation of ``model``."""
    chk = os.path.join(directory, CHECKPOINT)
    state_path = os.path.join(directory, STATE)
    for path in (chk, state_path):
        if not os.path.isfile(path):
            raise ValueError(f"resume: no checkpoint file {path}")
    simulation.loadCheckpoint(chk)
    with np.load(state_path) as arrays:
        if int(arrays["step"]) != simulation.currentStep:
            raise ValueError(f"resume: checkpoint files disagree (OpenMM at step {simulation.currentStep}, "
                             f"openmm-mpc state at step {int(arrays['step'])}); the run was killed while writing")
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
        if profiles is not None and "profile_counts" in arrays:
            profiles.counts = list(arrays["profile_counts"])
            profiles.twice_kinetic = list(arrays["profile_twice_kinetic"])
            profiles.weight_sums = list(arrays["profile_weight_sums"])
    return simulation.currentStep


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
