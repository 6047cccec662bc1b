"""Checks of the machine a command runs on, made before anything runs or is written.

Each raises ValueError with one line naming the parameter and what is allowed: the platform
(:func:`check_platform`) and the output directory or file (:func:`check_output_directory`,
:func:`check_output_file`).
"""

import os
import tempfile

import openmm


def available_platforms():
    """Names of the OpenMM platforms registered here."""
    return [openmm.Platform.getPlatform(index).getName() for index in range(openmm.Platform.getNumPlatforms())]


def _first_line(error):
    return (str(error).strip().splitlines() or [type(error).__name__])[0]


def check_platform(name):
    """ValueError unless OpenMM's platform ``name`` is registered and can create a Context here.

    A one-particle Context is created and discarded: a CUDA platform whose plugin loads on a
    machine without a GPU fails there, not hours later.
    """
    try:
        platform = openmm.Platform.getPlatformByName(name)
    except Exception:  # noqa: BLE001 - OpenMMException, or anything else the plugin raises
        raise ValueError(f"platform: {name!r} is not available here; allowed: {available_platforms()}") from None
    system = openmm.System()
    system.addParticle(1.0)
    try:
        context = openmm.Context(system, openmm.VerletIntegrator(0.001), platform)
    except Exception as error:  # noqa: BLE001
        usable = [other for other in available_platforms() if other != name]
        raise ValueError(f"platform: {name!r} cannot create a context here ({_first_line(error)}); "
                         f"allowed: {usable}") from None
    del context


def _nearest_existing(path):
    path = os.path.abspath(path)
    while not os.path.exists(path):
        path = os.path.dirname(path)
    return path


def _require_writable_directory(directory, name, shown):
    try:
        with tempfile.TemporaryFile(dir=directory):
            pass
    except OSError as error:
        raise ValueError(f"{name}: cannot write into {shown} ({error.strerror or error}); allowed: a directory "
                         "you can write to") from None


def check_output_directory(path, name="out"):
    """ValueError unless ``path`` is a directory, or can be made one, that can be written to.

    Nothing is created: the nearest existing directory above ``path`` is tried with a temporary
    file that is deleted at once.
    """
    existing = _nearest_existing(path)
    if not os.path.isdir(existing):
        what = path if existing == os.path.abspath(path) else f"{path} (its parent {existing})"
        raise ValueError(f"{name}: {what} is a file, not a directory; allowed: a new or existing directory")
    _require_writable_directory(existing, name, path)


def check_output_file(path, name="out"):
    """ValueError unless the file ``path`` can be written (not a directory; its directory writable)."""
    if os.path.isdir(path):
        raise ValueError(f"{name}: {path} is a directory; allowed: a file name")
    directory = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(directory):
        raise ValueError(f"{name}: the directory {directory} of {path} does not exist; allowed: a file in an "
                         "existing directory")
    _require_writable_directory(directory, name, directory)
