"""The run's trajectory file: a fresh one, or the one of a resumed run cut back to its checkpoint.

The file records the run identity (:func:`openmm_mpc.run.record.run_identity`) as the HDF5
attribute ``openmm_mpc_run_id`` of its root group, so a resume can check it continues the run
that wrote the frames.
"""

import os

RUN_ID_ATTRIBUTE = "openmm_mpc_run_id"


def open_trajectory(path, interval, start_step=0, run_id=None):
    """An mdtraj HDF5Reporter writing positions and velocities to ``path`` every ``interval`` steps.

    Parameters
    ----------
    path : str
        The HDF5 trajectory file.
    interval : int
        MD steps between frames.
    start_step : int
        Step the run starts from. 0 (default): a new run, a stale file at ``path`` is removed.
        Otherwise a resumed run: the file keeps the ``start_step // interval`` frames written up to
        the checkpoint and the new frames are appended.
    run_id : str or None
        The run identity, recorded in a new file (default None: none).

    Returns
    -------
    mdtraj.reporters.HDF5Reporter
        Unwrapped positions, nm (``enforcePeriodicBox=False``: the frames follow the particles).
    """
    from mdtraj.formats import HDF5TrajectoryFile
    from mdtraj.reporters import HDF5Reporter

    if start_step and os.path.exists(path):
        truncate_trajectory(path, start_step // interval)
        target = HDF5TrajectoryFile(path, "a")
    else:
        if os.path.exists(path):
            os.unlink(path)
        target = HDF5TrajectoryFile(path, "w")
        if run_id is not None:
            target._handle.set_node_attr("/", RUN_ID_ATTRIBUTE, run_id)
            target.flush()
    return HDF5Reporter(target, interval, velocities=True, enforcePeriodicBox=False)


def trajectory_identity(path):
    """The run identity recorded in the trajectory ``path``; None if it records none."""
    import tables

    with tables.open_file(path, "r") as handle:
        attributes = handle.root._v_attrs
        return str(attributes[RUN_ID_ATTRIBUTE]) if RUN_ID_ATTRIBUTE in attributes._v_attrnames else None


def truncate_trajectory(path, frames):
    """Keep the first ``frames`` frames of every array in ``path`` (a missing file is left missing).

    A run killed after its last checkpoint may have written frames past it; the resumed run
    writes them again.
    """
    import tables

    if not os.path.exists(path):
        return
    with tables.open_file(path, "a") as handle:
        for node in handle.walk_nodes("/", classname="EArray"):
            if node.nrows > frames:
                node.truncate(frames)
