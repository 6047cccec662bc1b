"""Native weighted LJ against OpenMM's NonbondedForce, and the coupled box against the all-LJ box.

    python benchmarks/native_lj.py [--n 32000] [--threads 2] [--repeats 5] [--steps 20]

Argon-like LJ (σ = 0.34 nm, ε = 0.99774 kJ/mol, m = 39.948 amu), ρ* = 0.8, r_c = 2.5σ, T = 150 K,
cubic box, CPU platform, VerletIntegrator (dt = 0.01 ps). Both systems start from the same
configuration, equilibrated briefly with NonbondedForce. Times are medians of ``--repeats`` blocks of
``--steps`` steps, measured in one run.

1. Pure LJ box, w ≡ 1: time per step of WeightedLJForce (per-particle w = 1; and slab geometry
   covering the box) over NonbondedForce. Target ≤ 1.5.
2. Coupled box: a slab with a fraction f of the particles at w > 0 (f = 0.25, 0.5): weighted LJ
   from the slab geometry + buffer force + MPC collision every 30 steps (a = 0.7 nm, 130°, MBS),
   time per step (= per simulated ps, same dt) of the all-LJ NonbondedForce box over it
   (the speedup). Target ≥ 0.8 / f.
"""

import argparse
import statistics
import time

import numpy as np
import openmm
from openmm import unit

from openmm_mpc import SlabGeometry
from openmm_mpc.backends import native

SIGMA, EPSILON, MASS = 0.34, 0.99774, 39.948
CUTOFF = 2.5 * SIGMA
TEMPERATURE = 150.0
DT = 0.01


def start_configuration(n, seed=1):
    box = (n / (0.8 / SIGMA**3)) ** (1 / 3)
    per_edge = int(np.ceil(n ** (1 / 3)))
    rng = np.random.default_rng(seed)
    grid = np.stack(np.meshgrid(*[np.arange(per_edge)] * 3, indexing="ij"), -1).reshape(-1, 3)
    chosen = rng.choice(len(grid), n, replace=False)
    positions = (grid[chosen] + 0.5) * (box / per_edge) + rng.uniform(-0.02, 0.02, (n, 3)) * (box / per_edge)
    kT = 0.00831446261815324 * TEMPERATURE
    velocities = rng.normal(size=(n, 3)) * np.sqrt(kT / MASS)
    velocities -= velocities.mean(axis=0)
    return box, positions, velocities


def nonbonded():
    force = openmm.NonbondedForce()
    force.setNonbondedMethod(openmm.NonbondedForce.CutoffPeriodic)
    force.setCutoffDistance(CUTOFF)
    force.setUseDispersionCorrection(False)
    force.setUseSwitchingFunction(False)
    return force


def context(box, positions, velocities, forces, threads):
    system = openmm.System()
    system.setDefaultPeriodicBoxVectors(openmm.Vec3(box, 0, 0), openmm.Vec3(0, box, 0), openmm.Vec3(0, 0, box))
    for _ in range(len(positions)):
        system.addParticle(MASS)
    for force in forces:
        if isinstance(force, openmm.NonbondedForce):
            for _ in range(len(positions)):
                force.addParticle(0.0, SIGMA, EPSILON)
        system.addForce(force)
    integrator = openmm.VerletIntegrator(DT)
    ctx = openmm.Context(system, integrator, openmm.Platform.getPlatformByName("CPU"), {"Threads": str(threads)})
    ctx.setPositions(positions)
    ctx.setVelocities(velocities)
    return ctx, integrator


def time_per_step(runs, steps, repeats):
    """Median seconds per step of each (context, integrator), blocks interleaved across the runs so that
    all see the same machine load."""
    for ctx, integrator in runs:
        integrator.step(steps)  # warm up (neighbour lists, thread pools)
    times = [[] for _ in runs]
    for _ in range(repeats):
        for index, (ctx, integrator) in enumerate(runs):
            start = time.perf_counter()
            integrator.step(steps)
            ctx.getState(getEnergy=False)
            times[index].append((time.perf_counter() - start) / steps)
    return [statistics.median(t) for t in times]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=32000)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--steps", type=int, default=20)
    parser.add_argument("--equilibration", type=int, default=100)
    args = parser.parse_args()

    box, positions, velocities = start_configuration(args.n)
    ctx, integrator = context(box, positions, velocities, [nonbonded()], args.threads)
    integrator.step(args.equilibration)
    state = ctx.getState(getPositions=True, getVelocities=True)
    positions = state.getPositions(asNumpy=True).value_in_unit(unit.nanometer)
    velocities = state.getVelocities(asNumpy=True).value_in_unit(unit.nanometer / unit.picosecond)
    del ctx, integrator
    print(f"N = {args.n}, box = {box:.3f} nm, CPU platform, {args.threads} threads, median of {args.repeats} x "
          f"{args.steps} steps")

    runs = {"nonbonded": context(box, positions, velocities, [nonbonded()], args.threads),
            "weighted w=1": context(box, positions, velocities,
                                    [native.weighted_lj_force(SIGMA, EPSILON, CUTOFF, weights=np.ones(args.n))],
                                    args.threads),
            "weighted slab w=1": context(box, positions, velocities,
                                         [native.weighted_lj_force(SIGMA, EPSILON, CUTOFF,
                                                                   geometry=SlabGeometry(2 * box, 0.0, center=0.5 * box))],
                                         args.threads)}
    active = {}
    for fraction in (0.25, 0.5):
        # a slab whose w > 0 region (atomistic part plus two buffers of 0.05 L) is a fraction f of the box
        buffer_width = 0.05 * box
        geometry = SlabGeometry(fraction * box - 2 * buffer_width, buffer_width, center=0.5 * box)
        active[fraction] = float(np.mean(geometry.switching_weight(np.mod(positions[:, 0], box), box) > 0))
        cells = int(round(box / 0.7))
        forces = [native.weighted_lj_force(SIGMA, EPSILON, CUTOFF, geometry=geometry),
                  native.buffer_force(np.zeros(101), geometry),
                  native.mpc_collision_force(box / cells, 30, 130 * unit.degree, 7, geometry=geometry,
                                             temperature=TEMPERATURE)]
        runs[f"coupled {fraction}"] = context(box, positions, velocities, forces, args.threads)
    t = dict(zip(runs, time_per_step(list(runs.values()), args.steps, args.repeats)))
    t_nb = t["nonbonded"]
    print(f"pure LJ: NonbondedForce {1e3 * t_nb:.2f} ms/step; WeightedLJForce w=1 per particle "
          f"{1e3 * t['weighted w=1']:.2f} ms/step (ratio {t['weighted w=1'] / t_nb:.2f}), w=1 from slab geometry "
          f"{1e3 * t['weighted slab w=1']:.2f} ms/step (ratio {t['weighted slab w=1'] / t_nb:.2f}); target <= 1.5")
    for fraction in (0.25, 0.5):
        t_c = t[f"coupled {fraction}"]
        print(f"coupled f = {fraction} (measured fraction with w > 0: {active[fraction]:.3f}): {1e3 * t_c:.2f} ms/step, "
              f"speedup over all-LJ NonbondedForce {t_nb / t_c:.2f}; target >= {0.8 / fraction:.1f}")

if __name__ == "__main__":
    main()
