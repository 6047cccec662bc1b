"""What setup.py needs to build the device kernel libraries (one per platform, beside the extension).

Each library holds platforms/common (the kernels, written once against OpenMM's common-compute API)
and one platform's factory, and links that platform's OpenMM library. It is optional: a platform whose
OpenMM library or headers are missing here is skipped with a message, not an error.
"""

import os

HERE = os.path.dirname(os.path.abspath(__file__))
COMMON = os.path.join(HERE, "common")
KERNELS = os.path.join(COMMON, "src", "kernels")
# The names in CommonMPCKernelSources.h: one string per kernels/<name>.cc.
KERNEL_FILES = ("region", "philox", "cells", "mpcCollision", "bufferForce", "weightedLJ")


def embed_kernels(output_dir):
    """Write CommonMPCKernelSources.cpp (each kernels/*.cc as a C++ raw string) into ``output_dir``; its path."""
    os.makedirs(output_dir, exist_ok=True)
    lines = ['#include "CommonMPCKernelSources.h"', "", "using namespace OpenMMMPC;", ""]
    for name in KERNEL_FILES:
        with open(os.path.join(KERNELS, name + ".cc")) as source:
            text = source.read()
        if ")MPCKERNEL\"" in text:
            raise RuntimeError(f"kernels/{name}.cc contains the raw-string delimiter")
        lines.append(f'const std::string CommonMPCKernelSources::{name} = R"MPCKERNEL({text})MPCKERNEL";')
    path = os.path.join(output_dir, "CommonMPCKernelSources.cpp")
    content = "\n".join(lines) + "\n"
    if not os.path.isfile(path) or open(path).read() != content:  # unchanged: no rebuild
        with open(path, "w") as out:
            out.write(content)
    return path


def _find_header(name, roots):
    """The first of ``roots`` that holds the header ``name``, or None."""
    return next((root for root in roots if os.path.isfile(os.path.join(root, name))), None)


def device_libraries(openmm_include, openmm_lib):
    """(platform, sources, include dirs, library dirs, libraries) of each device library that can be
    built here, and the messages for those that cannot."""
    plugins = os.path.join(openmm_lib, "plugins")
    common_sources = sorted(os.path.join(COMMON, "src", f) for f in os.listdir(os.path.join(COMMON, "src")) if f.endswith(".cpp"))
    includes = [os.path.join(HERE, "..", "openmmapi", "include"), os.path.join(COMMON, "include"), os.path.join(COMMON, "src"),
                os.path.join(HERE, "cpu", "src"), openmm_include]  # cpu/src: the header-only Philox.h
    found, skipped = [], []
    site = os.path.dirname(os.path.dirname(os.path.abspath(openmm_include)))  # OpenMM.libs/include -> site-packages
    system = ["/usr/include", "/usr/local/include"]
    # CUDA's headers: the toolkit's, or those of the PyPI packages openmm-cuda-12 depends on
    # (nvidia-cuda-runtime-cu12: cuda.h; nvidia-cuda-nvcc-cu12: the crt/ headers cuda.h includes).
    cuda = [os.path.join(site, "nvidia", "cuda_runtime", "include"), os.path.join(site, "nvidia", "cuda_nvcc", "include"),
            "/usr/local/cuda/include"] + system
    candidates = [
        ("OpenCL", os.path.join(HERE, "opencl"), "OpenMMOpenCL", ["OpenCL"], "opencl/OpenCLContext.h",
         ["CL/cl.h"], system, "apt-get install opencl-headers ocl-icd-opencl-dev"),
        ("CUDA", os.path.join(HERE, "cuda"), "OpenMMCUDA", [], "cuda/CudaContext.h",
         ["cuda.h", "crt/host_defines.h"], cuda, "the CUDA toolkit, or pip install nvidia-cuda-runtime-cu12 nvidia-cuda-nvcc-cu12"),
    ]
    for platform, folder, library, system_libraries, header, system_headers, roots, hint in candidates:
        if not os.path.isfile(os.path.join(plugins, "lib" + library + ".so")):
            skipped.append(f"{platform} kernels not built: the openmm wheel has no lib{library}.so here"
                           + (" (pip install 'openmm[cuda12]' provides it)" if platform == "CUDA" else ""))
            continue
        if not os.path.isfile(os.path.join(openmm_include, "openmm", header)):
            skipped.append(f"{platform} kernels not built: openmm/{header} is missing")
            continue
        missing = [needed for needed in system_headers if _find_header(needed, roots) is None]
        if missing:
            skipped.append(f"{platform} kernels not built: {missing[0]} not found ({hint})")
            continue
        header_dirs = sorted({_find_header(needed, roots) for needed in system_headers} - set(system))
        sources = common_sources + [os.path.join(folder, "src", f) for f in sorted(os.listdir(os.path.join(folder, "src")))
                                    if f.endswith(".cpp")]
        folder_includes = [os.path.join(folder, "include")] if os.path.isdir(os.path.join(folder, "include")) else []
        found.append((platform, sources, folder_includes + includes + header_dirs, [openmm_lib, plugins],
                      ["OpenMM", library] + system_libraries))
    return found, skipped


if __name__ == "__main__":  # the C++ tests' Makefile: python device_build.py <output dir>
    import sys

    print(embed_kernels(sys.argv[1]))
