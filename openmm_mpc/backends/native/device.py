"""The device kernel libraries beside the extension (plugin/platforms/{opencl,cuda}): loading one
registers its kernels with its OpenMM platform, so a Context on that platform collides on the device.

They are shared libraries, not Python modules: each is loaded with ctypes (after ``import openmm``,
which has loaded OpenMM's platform plugins) and its ``registerKernelFactories`` called, as OpenMM's
own plugin loader would. A library that is missing or does not load leaves its platform with the
host collider; :func:`device_kernels` says which.
"""

import ctypes
import glob
import importlib.machinery
import os

import openmm

#: The library of each platform, by file-name stem (setup.py's DEVICE_LIBRARIES).
LIBRARY_STEMS = {"OpenCL": "_openmm_mpc_opencl", "CUDA": "_openmm_mpc_cuda"}

_status = {}  # platform -> "loaded" or why not
_handles = []  # keep the libraries loaded


def _platform_names():
    return [openmm.Platform.getPlatform(i).getName() for i in range(openmm.Platform.getNumPlatforms())]


def _find(stem):
    here = os.path.dirname(os.path.abspath(__file__))
    for suffix in importlib.machinery.EXTENSION_SUFFIXES:
        matches = glob.glob(os.path.join(here, stem + suffix))
        if matches:
            return matches[0]
    return None


def load():
    """Load every device library whose platform OpenMM has here (once); returns :func:`device_kernels`."""
    if _status:
        return dict(_status)
    present = _platform_names()
    for platform, stem in LIBRARY_STEMS.items():
        path = _find(stem)
        if path is None:
            _status[platform] = "not built (no kernel library at install time; see plugin/README.md)"
        elif platform not in present:
            _status[platform] = f"not loaded (OpenMM has no {platform} platform here)"
        else:
            try:
                library = ctypes.CDLL(path)
                library.registerKernelFactories()
            except OSError as error:
                _status[platform] = f"not loaded ({error})"
            else:
                _handles.append(library)
                _status[platform] = "loaded"
    return dict(_status)


def device_kernels():
    """{platform: "loaded" or the reason not} for OpenCL and CUDA."""
    return load()
