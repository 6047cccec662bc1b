"""A run directory as a record: which files a run writes, the run's identity, the scene that ran.

A run directory holds one run. A new run into a directory that holds another run's files is
refused unless told to overwrite (then those files, and only those, are removed first); a
resume checks that the checkpoint, the trajectory and the summary carry the identity of the
scene it resumes (:func:`run_identity`), so that two runs are never mixed.
"""

import hashlib
import json
import os

from openmm_mpc.run.output import write_atomically
from openmm_mpc.scene import toml

SCENE_FILE = "scene.toml"
#: The copy of the buffer-force table in the run directory, named relatively in scene.toml.
TABLE_FILE = "buffer_force_table.csv"
SUMMARY_FILE = "summary.json"
FINAL_STATE_FILE = "final_state.xml"
LAST_GOOD_STATE_FILE = "last_good_state.xml"
TRAJECTORY_FILE = "trajectory.h5"
LOG_FILE = "log.csv"
PROFILES_FIGURE = "profiles.png"
CHECKPOINT_FILE = "checkpoint.npz"
#: Every file a run writes into its directory (what ``overwrite`` removes).
RUN_FILES = (SCENE_FILE, TABLE_FILE, SUMMARY_FILE, FINAL_STATE_FILE, LAST_GOOD_STATE_FILE, TRAJECTORY_FILE,
             LOG_FILE, PROFILES_FIGURE, CHECKPOINT_FILE)


class RunDirectoryError(ValueError):
    """The output directory holds another run's results (or is not a directory)."""


def run_identity(scene):
    """The identity of the run of ``scene``: ``"<hash>-seed<seed>"``, the same for all its resumes.

    The hash (SHA-256, first 16 hex digits) is that of the scene's TOML tables without the step
    count (a resume changes it) and the execution settings (platform, backend and threads may
    change on resume; they change the rounding, not the model), with the buffer-force table by
    its content rather than its path (a run directory keeps its own copy).

    Parameters
    ----------
    scene : Scene

    Returns
    -------
    str
    """
    data = scene.to_dict()
    data["run"] = {key: value for key, value in data["run"].items() if key != "steps"}
    data.pop("execution", None)
    if scene.buffer_force_table is not None:
        with open(scene.buffer_force_table, "rb") as stream:
            section = data[toml.BUFFER_SECTION]  # the table by content; its reach into the core stays
            section["table_sha256"] = hashlib.sha256(stream.read()).hexdigest()
            del section["table"]
    digest = hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()[:16]
    return f"{digest}-seed{scene.run.seed}"


def prepare_run_directory(out, overwrite=False, keep=()):
    """Make ``out`` ready for a new run: created if missing; RunDirectoryError if it holds a run's files.

    Parameters
    ----------
    out : str
    overwrite : bool
        Remove the files a run writes (:data:`RUN_FILES`, and temporary files of an atomic write
        that was killed) instead of refusing; other files are left alone (default False).
    keep : iterable of str
        Files the new run still reads (its scene's buffer-force table may be the old run's copy,
        named by ``--config out/scene.toml``): never removed.
    """
    if os.path.exists(out) and not os.path.isdir(out):
        raise RunDirectoryError(f"--out {out}: exists and is not a directory; choose another --out")
    os.makedirs(out, exist_ok=True)
    present = [name for name in RUN_FILES if os.path.lexists(os.path.join(out, name))]
    if present and not overwrite:
        raise RunDirectoryError(f"--out {out}: holds the results of another run ({', '.join(present)}); "
                                f"pass --overwrite to replace them, --resume {out} to continue that run, "
                                f"or choose another --out")
    kept = [path for path in keep if path is not None and os.path.exists(path)]
    for name in present + [name for name in os.listdir(out) if name.startswith(".tmp-")]:
        path = os.path.join(out, name)
        if not any(os.path.samefile(path, other) for other in kept):
            os.unlink(path)


def write_scene_record(scene, out):
    """Write the scene that ran to ``out/scene.toml`` atomically, portable with its directory.

    A buffer-force table is copied into the directory as :data:`TABLE_FILE` (unless it is that
    file already) and scene.toml names it by that relative name, so the directory can be moved or
    copied to another machine and resumed there.

    Parameters
    ----------
    scene : Scene
        With the backend that ran (not "auto").
    out : str

    Returns
    -------
    str
        The TOML text written.
    """
    data = scene.to_dict()
    if scene.buffer_force_table is not None:
        copy = os.path.join(out, TABLE_FILE)
        if not (os.path.exists(copy) and os.path.samefile(copy, scene.buffer_force_table)):
            with open(scene.buffer_force_table, "rb") as stream:
                write_atomically(copy, stream.read(), mode="wb")
        data[toml.BUFFER_SECTION]["table"] = TABLE_FILE  # the section's other keys (core_reach_nm) stay
    text = toml.dumps(data)
    write_atomically(os.path.join(out, SCENE_FILE), text)
    return text


def recorded_identity(out, name):
    """The run identity recorded in ``out/name`` (summary.json or trajectory.h5); None if it has none."""
    path = os.path.join(out, name)
    if not os.path.exists(path):
        return None
    if name == SUMMARY_FILE:
        with open(path) as stream:
            return json.load(stream).get("run_id")
    from openmm_mpc.run.trajectory import trajectory_identity

    return trajectory_identity(path)


def check_resumable(out, identity, checkpoint_identity):
    """ValueError unless the checkpoint, trajectory and summary in ``out`` are all of the run ``identity``.

    Parameters
    ----------
    out : str
    identity : str
        :func:`run_identity` of the scene being resumed.
    checkpoint_identity : str or None
        The identity the checkpoint records.
    """
    records = {"the checkpoint": checkpoint_identity}
    records.update({name: recorded_identity(out, name) for name in (TRAJECTORY_FILE, SUMMARY_FILE)})
    for what, recorded in records.items():
        if recorded != identity and (recorded is not None or what == "the checkpoint"):
            raise ValueError(f"resume: {what} in {out} belongs to another run (run id {recorded}) than its "
                             f"{SCENE_FILE} (run id {identity}); the directory mixes two runs: start a new run "
                             f"with --overwrite or another --out")
