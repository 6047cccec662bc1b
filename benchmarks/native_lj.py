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
from openmm_mpc import native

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


def time_per_step(ctx, integrator, steps, repeats):
    integrator.step(steps)  # warm up (neighbour lists, thread pools)
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        integrator.step(steps)
        ctx.getState(getEnergy=False)  # make sure the steps are done
        times.append((time.perf_counter() - start) / steps)
    return statistics.median(times)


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

    t_nb = time_per_step(*context(box, positions, velocities, [nonbonded()], args.threads), args.steps, args.repeats)
    ones = native.weighted_lj_force(SIGMA, EPSILON, CUTOFF, weights=np.ones(args.n))
    t_w = time_per_step(*context(box, positions, velocities, [ones], args.threads), args.steps, args.repeats)
    whole = native.weighted_lj_force(SIGMA, EPSILON, CUTOFF, geometry=SlabGeometry(2 * box, 0.0, center=0.5 * box))
    t_g = time_per_step(*context(box, positions, velocities, [whole], args.threads), args.steps, args.repeats)
    print(f"pure LJ: NonbondedForce {1e3 * t_nb:.2f} ms/step; WeightedLJForce w=1 per particle {1e3 * t_w:.2f} ms/step "
          f"(ratio {t_w / t_nb:.2f}), w=1 from slab geometry {1e3 * t_g:.2f} ms/step (ratio {t_g / t_nb:.2f}); "
          f"target <= 1.5")

    for fraction in (0.25, 0.5):
        buffer_width = 0.1 * box
        atomistic_width = fraction * box - buffer_width  # w > 0 over a width f·L (two buffers of 0.05 L... each)
        atomistic_width = fraction * box - 2 * (0.5 * buffer_width)
        geometry = SlabGeometry(atomistic_width, 0.5 * buffer_width, center=0.5 * box)
        w = geometry.switching_weight(np.mod(positions[:, 0], box), box)
        active = float(np.mean(w > 0))
        cells = int(round(box / 0.7))
        forces = [native.weighted_lj_force(SIGMA, EPSILON, CUTOFF, geometry=geometry),
                  native.buffer_force(np.zeros(101), geometry),
                  native.mpc_collision_force(box / cells, 30, 130 * unit.degree, 7, geometry=geometry,
                                             temperature=TEMPERATURE)]
        t_c = time_per_step(*context(box, positions, velocities, forces, args.threads), args.steps, args.repeats)
        print(f"coupled f = {fraction} (measured fraction with w > 0: {active:.3f}): {1e3 * t_c:.2f} ms/step, speedup "
              f"over all-LJ NonbondedForce {t_nb / t_c:.2f}; target >= {0.8 / fraction:.1f}")


if __name__ == "__main__":
    main()
