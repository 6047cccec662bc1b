"""Steps per second of the default scene on both backends, against plain OpenMM in the same run.

Plain OpenMM: the same particles fully atomistic with NonbondedForce (no MPC). Runs are
interleaved (reference, native, native without the thermostat's passes between collisions,
plain) and repeated; medians are printed with their ratios.

    python benchmarks/default_scene.py [--steps 1000] [--repeats 5] [--threads 2]
"""

import argparse
import time

import numpy as np

import openmm_mpc
from openmm_mpc import SlabGeometry


def timed_simulation(scene, threads):
    model = openmm_mpc.build_model(scene)
    simulation = model.create_simulation(properties={"Threads": str(threads)})
    simulation.step(200)  # warm up: lists, lattice melting
    return model, simulation


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=1000)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--threads", type=int, default=2)
    args = parser.parse_args()
    scene = openmm_mpc.Scene.default()
    plain_scene = scene.replace(geometry=SlabGeometry(scene.box.lengths[0], 0.0), backend="reference")
    runs = {"reference": timed_simulation(scene.replace(backend="reference"), args.threads),
            "native": timed_simulation(scene.replace(backend="native"), args.threads),
            "native, no passes": timed_simulation(scene.replace(backend="native", collision=scene.collision.replace(
                thermostat=scene.collision.thermostat.replace(passes_between_collisions=0))), args.threads),
            "plain NonbondedForce": timed_simulation(plain_scene, args.threads)}
    times = {name: [] for name in runs}
    for _ in range(args.repeats):
        for name, (_, simulation) in runs.items():
            start = time.perf_counter()
            simulation.step(args.steps)
            times[name].append(time.perf_counter() - start)
    plain = np.median(times["plain NonbondedForce"])
    print(f"default scene: {scene.n_particles} particles, {args.steps} steps x {args.repeats}, {args.threads} threads")
    for name, values in times.items():
        median = np.median(values)
        print(f"{name:22s} {args.steps / median:8.1f} steps/s   {median / args.steps * 1e3:6.3f} ms/step   "
              f"time / plain = {median / plain:5.2f}")


if __name__ == "__main__":
    main()
