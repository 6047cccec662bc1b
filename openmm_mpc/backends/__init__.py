"""Backends: each turns the scene's parts into OpenMM forces (reference: stock OpenMM forces and NumPy;
native: the C++ plugin). :func:`select_backend` picks one; :mod:`.base` says what each answers."""

from openmm_mpc.backends.base import Backend


def native_available():
    """True when the native plugin is built and imports."""
    from openmm_mpc.backends import native

    return native.is_available()


def select_backend(name) -> Backend:
    """The backend called ``name`` ("auto", "reference" or "native"; validated by the run settings).

    "auto" takes the native backend where the plugin is built, else the reference one.
    """
    if name == "auto":
        name = "native" if native_available() else "reference"
    if name == "native":
        if not native_available():
            raise ValueError("backend: 'native' was requested but the native plugin is not built or does not import; "
                             "reinstall with a C++17 compiler available, or use backend='reference'")
        from openmm_mpc.backends.native.backend import NativeBackend

        return NativeBackend()
    from openmm_mpc.backends.reference.backend import ReferenceBackend

    return ReferenceBackend()
