"""Reference timing: OpenMM NonbondedForce (LJ only, CutoffPeriodic) on the CPU platform.

Reads the configuration written by `bench_lj --write-config FILE` (same N, box and positions as the
C++ benchmark), builds argon with sigma = 0.34 nm, eps = 0.99774 kJ/mol, rc = 2.5 sigma, no
dispersion correction, no switching, and reports
  - ms per MD step (VerletIntegrator, dt = 2 fs; includes OpenMM's own neighbour-list updates),
  - ms per getState(forces, energy) after setPositions with small random moves (the same
    pattern the C++ benchmark uses: rms 0.005 nm per call),
and compares OpenMM's forces with the kernel's w = 1 forces stored in the file (OpenMM CPU is
single precision, so agreement is ~1e-5 relative; this is an independent sanity check).

usage: python bench_openmm.py CONFIG [--threads 2] [--steps 200] [--repeats 5] [--reference-check]
"""
import argparse
import struct
import sys
import time

import numpy as np
import openmm
from openmm import unit

SIGMA, EPS = 0.34, 0.99774


def load(path):
    # layout (native endianness): int32 N, float64 L, float64 energy, N x 3 float64 positions,
    # N x 3 float64 forces
    with open(path, "rb") as fp:
        raw = fp.read()
    n = struct.unpack_from("i", raw, 0)[0]
    L, e = struct.unpack_from("dd", raw, 4)
    off = 4 + 16
    x = np.frombuffer(raw, dtype=np.float64, count=3 * n, offset=off).reshape(n, 3).copy()
    f = np.frombuffer(raw, dtype=np.float64, count=3 * n, offset=off + 24 * n).reshape(n, 3).copy()
    return n, L, e, x, f


def build(n, L, rc):
    system = openmm.System()
    system.setDefaultPeriodicBoxVectors(openmm.Vec3(L, 0, 0), openmm.Vec3(0, L, 0), openmm.Vec3(0, 0, L))
    nb = openmm.NonbondedForce()
    nb.setNonbondedMethod(openmm.NonbondedForce.CutoffPeriodic)
    nb.setCutoffDistance(rc)
    nb.setUseDispersionCorrection(False)
    nb.setUseSwitchingFunction(False)
    nb.setReactionFieldDielectric(1.0)
    for _ in range(n):
        system.addParticle(39.948)
        nb.addParticle(0.0, SIGMA, EPS)
    system.addForce(nb)
    return system


def reference_check(system, x, L, rc, e_kernel, f_kernel):
    """Kernel (w = 1) vs OpenMM Reference platform (double precision, unshifted LJ)."""
    ctx = openmm.Context(system, openmm.VerletIntegrator(0.001), openmm.Platform.getPlatformByName("Reference"))
    ctx.setPositions(x)
    st = ctx.getState(getForces=True, getEnergy=True)
    f_ref = st.getForces(asNumpy=True).value_in_unit(unit.kilojoule_per_mole / unit.nanometer)
    e_ref = st.getPotentialEnergy().value_in_unit(unit.kilojoule_per_mole)
    rms = np.sqrt(np.mean(np.sum(f_ref**2, axis=1)))
    dF = np.linalg.norm(f_ref - f_kernel, axis=1)
    # the kernel shifts each pair by -U(rc); OpenMM does not: count the pairs within rc
    from scipy.spatial import cKDTree

    tree = cKDTree(np.mod(x, L), boxsize=L)
    npairs = len(tree.query_pairs(rc, output_type="ndarray"))
    s6 = (SIGMA / rc) ** 6
    uc = 4 * EPS * (s6 * s6 - s6)
    e_shifted = e_ref - npairs * uc
    print(f"Reference platform (double) vs kernel: max|dF|/rms|F| = {dF.max() / rms:.2e}, "
          f"energy {e_shifted:.9f} vs {e_kernel:.9f} kJ/mol (rel. diff {abs(e_shifted - e_kernel) / abs(e_kernel):.1e}, "
          f"{npairs} pairs within rc)")
    del ctx


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("config")
    ap.add_argument("--threads", default="2")
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--no-reference-check", action="store_true",
                    help="skip the double-precision comparison with OpenMM's Reference platform")
    args = ap.parse_args()
    n, L, e_kernel, x, f_kernel = load(args.config)
    rc = 2.5 * SIGMA
    system = build(n, L, rc)
    platform = openmm.Platform.getPlatformByName("CPU")
    integ = openmm.VerletIntegrator(0.002)
    ctx = openmm.Context(system, integ, platform, {"Threads": args.threads})
    ctx.setPositions(x)
    ctx.setVelocitiesToTemperature(150.0, 1)
    st = ctx.getState(getForces=True, getEnergy=True)
    f_omm = st.getForces(asNumpy=True).value_in_unit(unit.kilojoule_per_mole / unit.nanometer)
    dF = np.linalg.norm(f_omm - f_kernel, axis=1)
    rms = np.sqrt(np.mean(np.sum(f_kernel**2, axis=1)))
    print(f"OpenMM {openmm.__version__} CPU platform, Threads={ctx.getPlatform().getPropertyValue(ctx, 'Threads')}, "
          f"N={n}, L={L:.4f} nm")
    print(f"forces OpenMM CPU (single precision) vs kernel: max|dF|/rms|F| = {dF.max() / rms:.2e}")

    if not args.no_reference_check:
        reference_check(system, x, L, rc, e_kernel, f_kernel)

    # relax the random start a little so that the MD steps are representative
    openmm.LocalEnergyMinimizer.minimize(ctx, 10.0, 50)
    ctx.setVelocitiesToTemperature(150.0, 1)
    integ.step(20)  # warm up
    step_ms = []
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        integ.step(args.steps)
        ctx.getState(getEnergy=True)  # make sure the work is done
        step_ms.append((time.perf_counter() - t0) * 1e3 / args.steps)
    print(f"NonbondedForce MD step (Verlet, 2 fs): median {np.median(step_ms):.3f} ms/step "
          f"(min {np.min(step_ms):.3f}) over {args.repeats} x {args.steps} steps")

    rng = np.random.default_rng(5)
    y = x.copy()
    calls = max(20, args.steps // 4)
    call_ms = []
    for _ in range(args.repeats):
        tot = 0.0
        for _ in range(calls):
            y += rng.normal(0.0, 0.005 / np.sqrt(3.0), size=y.shape)
            t0 = time.perf_counter()
            ctx.setPositions(y)
            ctx.getState(getForces=True, getEnergy=True)
            tot += time.perf_counter() - t0
        call_ms.append(tot * 1e3 / calls)
    print(f"NonbondedForce setPositions+getState(forces,energy) with 0.005 nm moves: median {np.median(call_ms):.3f} "
          f"ms/call (min {np.min(call_ms):.3f})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
