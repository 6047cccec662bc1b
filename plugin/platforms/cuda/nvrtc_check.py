"""Compile every device program of platforms/common with NVRTC, as the CUDA platform would (no GPU needed).

    pip install nvidia-cuda-nvrtc-cu12      # PyPI: NVRTC's shared library
    python plugin/platforms/cuda/nvrtc_check.py [--arch compute_80]

OpenMM's CUDA platform compiles a program's source behind its own prologue of the common-compute
macros (KERNEL, GLOBAL, LOCAL, GROUP_ID, ATOMIC_ADD, real4, mixed, ...). That prologue lives inside
libOpenMMCUDA; this script writes the same definitions (a stand-in, not OpenMM's text) and the
defines each kernel class sets, for single, mixed and double precision, and compiles each program
with NVRTC: a syntax or type error that only CUDA would see shows here. It proves nothing about
results; the kernels have not run on a GPU. Exit status 1 if any program fails, with NVRTC's log.
"""

import argparse
import ctypes
import glob
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
KERNELS = os.path.join(HERE, "..", "common", "src", "kernels")

PROLOGUE = """
#define KERNEL extern "C" __global__
#define DEVICE __device__
#define LOCAL __shared__
#define LOCAL_ARG
#define GLOBAL
#define RESTRICT __restrict__
#define LOCAL_ID threadIdx.x
#define LOCAL_SIZE blockDim.x
#define GLOBAL_ID (blockIdx.x*blockDim.x+threadIdx.x)
#define GLOBAL_SIZE (blockDim.x*gridDim.x)
#define GROUP_ID blockIdx.x
#define NUM_GROUPS gridDim.x
#define SYNC_THREADS __syncthreads();
#define SYNC_WARPS __syncwarp();
#define MEM_FENCE __threadfence_block();
#define ATOMIC_ADD(dest, value) atomicAdd(dest, value)
typedef long long mm_long;
typedef unsigned long long mm_ulong;
"""

PRECISIONS = {
    "single": "typedef float real;\ntypedef float4 real4;\ntypedef float mixed;\ntypedef float4 mixed4;\n",
    "mixed": "typedef float real;\ntypedef float4 real4;\ntypedef double mixed;\ntypedef double4 mixed4;\n",
    "double": "typedef double real;\ntypedef double4 real4;\ntypedef double mixed;\ntypedef double4 mixed4;\n",
}


def source(name):
    with open(os.path.join(KERNELS, name + ".cc")) as handle:
        return handle.read()


def programs(precision):
    """(label, defines, sources) as CommonMPCKernels.cpp, CommonBufferForceKernel.cpp and CommonWeightedLJForceKernel.cpp build them."""
    mixed = {"MPC_MIXED_POSITIONS": "1"} if precision == "mixed" else {}
    lj_real = "double" if precision == "double" else "float"
    return [
        ("collision", {"COLL_REAL": "double", "SCAN_SIZE": "256", "COLL_BLOCK": "128", **mixed},
         ["region", "philox", "cells", "mpcCollision"]),
        ("buffer force", {"COLL_REAL": "double", "PADDED_NUM_ATOMS": "1024", **mixed}, ["region", "bufferForce"]),
        ("weighted LJ", {"COLL_REAL": lj_real, "SCAN_SIZE": "256", "PADDED_NUM_ATOMS": "1024", **mixed},
         ["region", "cells", "weightedLJ"]),
    ]


def load_nvrtc():
    import site
    roots = site.getsitepackages() + [site.getusersitepackages()]
    for root in roots:
        for path in glob.glob(os.path.join(root, "nvidia", "cuda_nvrtc", "lib", "libnvrtc.so*")):
            if ".alt." not in path:
                return ctypes.CDLL(path)
    sys.exit("nvrtc_check: libnvrtc not found; pip install nvidia-cuda-nvrtc-cu12")


def compile_program(nvrtc, text, arch):
    program = ctypes.c_void_p()
    if nvrtc.nvrtcCreateProgram(ctypes.byref(program), text.encode(), b"program.cu", 0, None, None) != 0:
        return False, "nvrtcCreateProgram failed"
    options = [f"--gpu-architecture={arch}".encode(), b"-default-device"]
    array = (ctypes.c_char_p * len(options))(*options)
    status = nvrtc.nvrtcCompileProgram(program, len(options), array)
    size = ctypes.c_size_t()
    nvrtc.nvrtcGetProgramLogSize(program, ctypes.byref(size))
    log = ctypes.create_string_buffer(size.value)
    nvrtc.nvrtcGetProgramLog(program, log)
    nvrtc.nvrtcDestroyProgram(ctypes.byref(program))
    return status == 0, log.value.decode(errors="replace").strip()


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--arch", default="compute_80")
    args = parser.parse_args()
    nvrtc = load_nvrtc()
    failed = 0
    for precision, types in PRECISIONS.items():
        for label, defines, names in programs(precision):
            text = PROLOGUE + types + "".join(f"#define {k} {v}\n" for k, v in defines.items())
            text += "".join(source(name) for name in names)
            ok, log = compile_program(nvrtc, text, args.arch)
            print(f"{label:13s} {precision:7s} {'ok' if ok else 'FAILED'}")
            if not ok:
                failed += 1
                print(log)
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
