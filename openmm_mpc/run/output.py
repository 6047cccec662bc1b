"""Writing run outputs: atomic files and the summary (the figures are in :mod:`openmm_mpc.run.figures`)."""

import json
import os
import secrets

import numpy as np


def write_atomically(path, text, mode="w"):
    """Write ``text`` (str, or bytes with ``mode="wb"``) to ``path`` through a temporary file and a rename.

    The temporary file lies in the same directory (a rename there is atomic), so a reader or a
    run killed at any moment sees the old file or the new one, never half of one. It is created
    with permissions 0666 less the umask, as :func:`open` would create ``path`` (not the 0600 of
    :func:`tempfile.mkstemp`).
    """
    directory = os.path.dirname(os.path.abspath(path))
    temporary = os.path.join(directory, f".tmp-{os.path.basename(path)}-{os.getpid()}-{secrets.token_hex(4)}")
    try:
        handle = os.open(temporary, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
        with os.fdopen(handle, mode) as stream:
            stream.write(text)
        os.replace(temporary, path)
    except BaseException:
        if os.path.exists(temporary):
            os.unlink(temporary)
        raise


def write_json(path, data):
    """Write ``data`` as indented JSON to ``path`` atomically (NumPy values as plain numbers, NaN as null)."""
    write_atomically(path, json.dumps(data, indent=2, default=_jsonable) + "\n")


def _jsonable(value):
    if isinstance(value, np.ndarray):
        return [None if not np.isfinite(item) else float(item) for item in value.ravel()]
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")



def log(message):
    """Print one ``openmm-mpc: …`` line to standard error (where the progress goes, away from results)."""
    import sys

    print(f"openmm-mpc: {message}", file=sys.stderr, flush=True)
