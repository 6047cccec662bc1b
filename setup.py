"""openmm-mpc: hybrid Lennard-Jones / Multi-Particle Collision fluids in OpenMM."""

import glob
import os
import shutil
import subprocess
import sys

from setuptools import Extension, find_packages, setup
from setuptools.command.build_ext import build_ext

OPENMM_RELEASE = "8.6.1"  # the plugin and the package are built and run against exactly this release

HERE = os.path.dirname(os.path.abspath(__file__))
NATIVE_EXTENSION = "openmm_mpc.backends.native._openmm_mpc_native"
NATIVE_PACKAGE = NATIVE_EXTENSION.rpartition(".")[0]  # the SWIG-generated module goes next to the extension
SWIG_INTERFACE = os.path.join("plugin", "python", "openmm_mpc_native.i")
# The plugin in the layout of OpenMM's plugins: public headers (include) and sources (src) of each part.
PLUGIN_PARTS = [os.path.join("plugin", *part) for part in
                (("openmmapi",), ("platforms", "cpu"), ("serialization",), ("python",))]
# OPENMM_MPC_REQUIRE_NATIVE=1 (CI): the plugin is not optional, and any error building it fails the install.
REQUIRE_NATIVE = os.environ.get("OPENMM_MPC_REQUIRE_NATIVE", "") not in ("", "0")
# The device kernel libraries (plugin/platforms/device_build.py), beside the extension; loaded with ctypes by
# openmm_mpc/backends/native/device.py, never imported. OPENMM_MPC_REQUIRE_OPENCL=1 (CI): OpenCL's must build.
DEVICE_LIBRARIES = {"OpenCL": NATIVE_PACKAGE + "._openmm_mpc_opencl", "CUDA": NATIVE_PACKAGE + "._openmm_mpc_cuda"}
REQUIRE_OPENCL = os.environ.get("OPENMM_MPC_REQUIRE_OPENCL", "") not in ("", "0")


def _device_build():
    """plugin/platforms/device_build.py (a file of the source tree, not a package)."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("device_build", os.path.join(HERE, "plugin", "platforms", "device_build.py"))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _openmm_paths():
    """Include and library folders of the installed OpenMM wheel (OpenMM.libs next to the package)."""
    import openmm

    if openmm.__version__ != OPENMM_RELEASE:
        raise RuntimeError(f"the native plugin needs openmm=={OPENMM_RELEASE}, found {openmm.__version__}")
    root = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(openmm.__file__))), "OpenMM.libs")
    include, lib = os.path.join(root, "include"), os.path.join(root, "lib")
    if not os.path.isfile(os.path.join(include, "openmm", "internal", "CustomCPPForceImpl.h")):
        raise RuntimeError(f"OpenMM headers not found under {include}")
    return include, lib


def _swig_command():
    """The swig executable and its environment (the PyPI ``swig`` package, else swig on PATH)."""
    env = dict(os.environ)
    try:
        import swig

        executable = os.path.join(swig.BIN_DIR, "swig")
        if os.path.isfile(executable):
            env["SWIG_LIB"] = glob.glob(os.path.join(swig.SWIG_SHARE_DIR, "*"))[0]
            return executable, env
    except Exception:
        pass
    executable = shutil.which("swig") or shutil.which("swig4.0")
    if executable is None:
        raise RuntimeError("swig not found (pip install swig)")
    return executable, env


class OptionalNativeBuildExt(build_ext):
    """Builds the SWIG-wrapped C++ plugin; on failure warns and installs the pure-Python package.

    With OPENMM_MPC_REQUIRE_NATIVE=1 a failed native build is an error instead (the extension is then
    not optional either, so setuptools does not turn the compiler's error into a warning).
    """

    def finalize_options(self):
        super().finalize_options()
        if not self.parallel:
            self.parallel = max(1, min(4, os.cpu_count() or 1))

    def run(self):
        self._select_device_libraries()
        try:
            super().run()
        except Exception as error:  # noqa: BLE001 - any failure leaves the package usable without the plugin
            self._failed(error)

    def build_extension(self, ext):
        if ext.name in self.device_plans:
            return self._build_device(ext)
        if ext.name != NATIVE_EXTENSION:
            return super().build_extension(ext)
        try:
            self._build_native(ext)
        except Exception as error:  # noqa: BLE001
            self._failed(error)

    def copy_extensions_to_source(self):
        super().copy_extensions_to_source()
        # in-place builds: the SWIG-generated Python module goes next to the extension too
        build_py = self.get_finalized_command("build_py")
        for ext in self.extensions:
            if ext.name != NATIVE_EXTENSION:
                continue
            generated = os.path.join(self.build_lib, *NATIVE_PACKAGE.split("."), "openmm_mpc_native.py")
            package_dir = build_py.get_package_dir(NATIVE_PACKAGE)
            if os.path.isfile(generated):
                self.copy_file(generated, os.path.join(package_dir, "openmm_mpc_native.py"), level=self.verbose)

    def _select_device_libraries(self):
        """Keep the device libraries that can be built here; say why each other one is not."""
        self.device_plans = {}
        try:
            include, lib = _openmm_paths()
            found, skipped = _device_build().device_libraries(include, lib)
        except Exception as error:  # noqa: BLE001 - no OpenMM: the native build reports it
            found, skipped = [], [f"device kernels not built ({error})"]
        for platform, *plan in found:
            self.device_plans[DEVICE_LIBRARIES[platform]] = (platform, *plan)
        for message in skipped:
            if REQUIRE_OPENCL and message.startswith("OpenCL"):
                raise RuntimeError(message + " (OPENMM_MPC_REQUIRE_OPENCL is set)")
            sys.stderr.write(f"openmm-mpc: {message}\n")
        self.extensions = [ext for ext in self.extensions
                           if ext.name not in DEVICE_LIBRARIES.values() or ext.name in self.device_plans]

    def _build_device(self, ext):
        platform, sources, include_dirs, library_dirs, libraries = self.device_plans[ext.name]
        try:
            generated = _device_build().embed_kernels(os.path.join(self.build_temp, "device_kernels"))
            ext.sources = [os.path.relpath(source, HERE) for source in sources] + [generated]
            ext.include_dirs = include_dirs
            ext.library_dirs = library_dirs
            ext.libraries = libraries
            ext.extra_compile_args = ["-std=c++17", "-O3", "-ffp-contract=off", "-Wno-unused-parameter",
                                      "-Wno-ignored-attributes", "-Wno-deprecated-declarations"]
            origin = "-Wl,-rpath,$ORIGIN/" + "../" * NATIVE_EXTENSION.count(".") + "OpenMM.libs/lib"
            ext.extra_link_args = [origin, origin + "/plugins"] + ["-Wl,-rpath," + d for d in library_dirs]
            super().build_extension(ext)
        except Exception as error:  # noqa: BLE001
            if REQUIRE_OPENCL and platform == "OpenCL":
                raise
            sys.stderr.write(f"\nWARNING: openmm-mpc {platform} kernels not built ({error}); that platform "
                             "will collide on the host\n\n")

    def _failed(self, error):
        if REQUIRE_NATIVE:
            raise error
        sys.stderr.write(f"\nWARNING: openmm-mpc native plugin not built ({error}); "
                         "installing without it (openmm_mpc.backends.native.is_available() will be False)\n\n")

    def _build_native(self, ext):
        include, lib = _openmm_paths()
        output_dir = os.path.dirname(os.path.abspath(self.get_ext_fullpath(ext.name)))
        os.makedirs(output_dir, exist_ok=True)
        os.makedirs(self.build_temp, exist_ok=True)
        wrapper = os.path.join(self.build_temp, "openmm_mpc_native_wrap.cpp")
        swig, env = _swig_command()
        subprocess.check_call([swig, "-python", "-c++", "-I" + include, "-outdir", output_dir,
                               "-o", wrapper, SWIG_INTERFACE], cwd=HERE, env=env)
        sources = sorted(source for part in PLUGIN_PARTS for source in glob.glob(os.path.join(part, "src", "*.cpp")))
        ext.sources = [wrapper] + sources
        import numpy

        ext.include_dirs = [include] + [os.path.join(part, "include") for part in PLUGIN_PARTS] + [numpy.get_include()]
        ext.library_dirs = [lib]
        ext.libraries = ["OpenMM"]
        # -ffp-contract=off: no fused multiply-adds, so the collision rounds like the NumPy reference.
        ext.extra_compile_args = ["-std=c++17", "-O3", "-ffp-contract=off", "-fno-math-errno", "-Wno-unused-parameter",
                                  "-Wno-unused-variable"]
        # Installed: openmm_mpc/backends/native/ and OpenMM.libs/ are both in site-packages; also the
        # build-time location for in-place builds.
        ext.extra_link_args = ["-Wl,-rpath,$ORIGIN/" + "../" * NATIVE_EXTENSION.count(".") + "OpenMM.libs/lib",
                               "-Wl,-rpath," + lib]
        super().build_extension(ext)


setup(
    name="openmm-mpc",
    version="0.1.0",
    description="Adaptive-resolution coupling of a Lennard-Jones fluid to a Multi-Particle Collision fluid in OpenMM",
    packages=find_packages(include=["openmm_mpc", "openmm_mpc.*"]),
    package_data={"openmm_mpc": ["data/*.csv"]},
    python_requires=">=3.11",
    install_requires=[
        f"openmm=={OPENMM_RELEASE}",
        "numpy>=1.24",
        "scipy>=1.10",
        "mdtraj>=1.10",
        "tables>=3.8",
        "matplotlib>=3.7",
        "tomli-w>=1.0",
    ],
    extras_require={"test": ["pytest>=7"]},
    entry_points={"console_scripts": ["openmm-mpc=openmm_mpc.cli:main"]},
    ext_modules=[Extension(NATIVE_EXTENSION, sources=[SWIG_INTERFACE], language="c++", optional=not REQUIRE_NATIVE)]
    + [Extension(name, sources=[], language="c++", optional=not (REQUIRE_OPENCL and platform == "OpenCL"))
       for platform, name in DEVICE_LIBRARIES.items()],
    cmdclass={"build_ext": OptionalNativeBuildExt},
    zip_safe=False,
)
