"""Peak memory (RSS) of a coupled box on the native backend, N = 128,000 and 1,000,000.

    python benchmarks/native_memory.py [--n 128000 1000000]

Each N runs in a fresh subprocess: argon-like fluid at ρ* = 0.8 in a cubic box, a slab with a
quarter of the particles at w > 0, WeightedLJForce + BufferForce + MPCCollisionForce (colliding
every step), CPU platform, 2 threads, 3 steps. Prints the peak RSS of the process and, for scale,
that of the same process before the Context is created (positions and System only).
"""

import argparse
import json
import subprocess
import sys

CHILD = r"""
import json, resource, sys
import numpy as np, openmm
from openmm import unit
from openmm_mpc import SlabGeometry, native
n = int(sys.argv[1]); sigma = 0.34
box = (n / (0.8 / sigma**3)) ** (1 / 3)
rng = np.random.default_rng(0)
per_edge = int(np.ceil(n ** (1 / 3)))
grid = np.stack(np.meshgrid(*[np.arange(per_edge)] * 3, indexing="ij"), -1).reshape(-1, 3)
positions = (grid[rng.choice(len(grid), n, replace=False)] + 0.5) * (box / per_edge)
velocities = rng.normal(size=(n, 3)) * 0.18
system = openmm.System()
system.setDefaultPeriodicBoxVectors(openmm.Vec3(box, 0, 0), openmm.Vec3(0, box, 0), openmm.Vec3(0, 0, box))
for _ in range(n):
    system.addParticle(39.948)
geometry = SlabGeometry(0.15 * box, 0.05 * box, center=0.5 * box)
cells = int(round(box / 0.7))
system.addForce(native.weighted_lj_force(sigma, 0.99774, 2.5 * sigma, geometry=geometry))
system.addForce(native.buffer_force(np.zeros(201), geometry))
system.addForce(native.mpc_collision_force(box / cells, 1, 2.27, 1, geometry=geometry, temperature=150.0))
before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
integrator = openmm.VerletIntegrator(0.005)
context = openmm.Context(system, integrator, openmm.Platform.getPlatformByName("CPU"), {"Threads": "2"})
context.setPositions(positions)
context.setVelocities(velocities)
integrator.step(3)
print(json.dumps({"n": n, "before_context_MiB": before / 1024, "peak_MiB": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}))
"""


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, nargs="+", default=[128000, 1000000])
    args = parser.parse_args()
    for n in args.n:
        out = subprocess.run([sys.executable, "-c", CHILD, str(n)], capture_output=True, text=True, check=True)
        result = json.loads(out.stdout.strip().splitlines()[-1])
        print(f"N = {n:>8}: peak RSS {result['peak_MiB']:.0f} MiB "
              f"(before the Context: {result['before_context_MiB']:.0f} MiB)")


if __name__ == "__main__":
    main()
