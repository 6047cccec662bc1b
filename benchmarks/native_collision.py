"""The MPC collision alone: native (C++) against the NumPy reference, N = 32,000 and 128,000.

    python benchmarks/native_collision.py [--repeats 7]

~10 particles per cell (a = 0.7 nm), slab geometry (P = 1 − w(x_cm); 3/4 of the box is MPC),
MBS thermostat on. Times are medians; the ratio is NumPy time / native time measured in the same
run. "native" times call the C++ collision on NumPy arrays in place (MPCCollisionForce.collideInPlace, what
openmm_mpc.backends.native.collide wraps after validating its arguments), the calls of both interleaved; "in Context"
is the extra time per MD step of a Context whose MPCCollisionForce collides every step (CPU
platform), including the copies of positions and velocities out of and into the Context.
"""

import argparse
import os
import statistics
import time

import numpy as np
import openmm
from openmm import unit

from openmm_mpc import MBSThermostat, SlabGeometry, SRDCollision
from openmm_mpc.backends import native
from openmm_mpc._units import BOLTZMANN
from openmm_mpc.backends.reference.collision import collide

CELL = 0.7
KT = BOLTZMANN * 150.0
MASS = 39.948
SEED = 2024


def interleaved_medians(functions, repeats):
    """Median wall time of each function, the calls interleaved so that all see the same machine load."""
    times = [[] for _ in functions]
    for _ in range(repeats):
        for index, function in enumerate(functions):
            start = time.perf_counter()
            function()
            times[index].append(time.perf_counter() - start)
    return [statistics.median(t) for t in times]


def median_time(function, repeats):
    return interleaved_medians([function], repeats)[0]


def setup(cells):
    box = np.asarray(cells, dtype=float) * CELL
    n = int(10 * np.prod(cells))
    rng = np.random.default_rng(1)
    positions = rng.uniform(0, 1, (n, 3)) * box
    masses = np.full(n, MASS)
    velocities = rng.normal(size=(n, 3)) * np.sqrt(KT / MASS)
    geometry = SlabGeometry(0.15 * box[0], 0.05 * box[0], center=0.5 * box[0])
    return box, positions, velocities, masses, geometry


def in_context_overhead(box, positions, velocities, masses, force, threads, steps=20, repeats=5):
    """Seconds per step added by a force colliding every step, CPU platform."""
    result = []
    for with_force in (False, True):
        system = openmm.System()
        system.setDefaultPeriodicBoxVectors(*(openmm.Vec3(*row) for row in np.diag(box)))
        for m in masses:
            system.addParticle(m)
        if with_force:
            system.addForce(force)
        integrator = openmm.VerletIntegrator(0.001)
        context = openmm.Context(system, integrator, openmm.Platform.getPlatformByName("CPU"), {"Threads": str(threads)})
        context.setPositions(positions)
        context.setVelocities(velocities)
        integrator.step(2)
        advance = integrator.step
        result.append(median_time(lambda: advance(steps), repeats) / steps)
        del context, integrator
    return result[1] - result[0]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args()
    print(f"cores available: {os.cpu_count()}; median of {args.repeats}")
    print(f"{'N':>8} {'numpy ms':>9} {'native 1T ms':>12} {'native 2T ms':>12} {'ratio 1T':>8} {'ratio 2T':>8} "
          f"{'in Context 2T ms':>16} {'collisions/s/core (1T)':>22}")
    for cells in ((20, 16, 10), (40, 20, 16)):
        box, positions, velocities, masses, geometry = setup(cells)
        n = len(masses)
        rule = SRDCollision(CELL, 1, 130 * unit.degree, MBSThermostat(150.0))
        force = native.collision_force(rule, SEED, geometry=geometry)
        _, stats = native.collide(force, positions, velocities, masses, box, 5)
        work = velocities.copy()
        t_numpy, t1, t2 = interleaved_medians([
            lambda: collide(positions, velocities, masses, box, rule, SEED, 5, geometry=geometry, kT=KT),
            lambda: force.collideInPlace(positions, work, masses, None, *box, 5, 1),
            lambda: force.collideInPlace(positions, work, masses, None, *box, 5, 2)], args.repeats)
        times = {1: t1, 2: t2}
        context_force = native.collision_force(rule, SEED, geometry=geometry, num_threads=2)
        t_context = in_context_overhead(box, positions, velocities, masses, context_force, threads=2)
        rate = stats["collided_particles"] / times[1]
        print(f"{n:>8} {1e3 * t_numpy:>9.2f} {1e3 * times[1]:>12.2f} {1e3 * times[2]:>12.2f} "
              f"{t_numpy / times[1]:>8.1f} {t_numpy / times[2]:>8.1f} {1e3 * t_context:>16.2f} {rate:>22.3e}")
        print(f"{'':>8} ({stats['collided_particles']} of {n} particles in {stats['collided_cells']} colliding cells)")


if __name__ == "__main__":
    main()
