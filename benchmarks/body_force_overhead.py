"""What the body force costs: the default scene (with its buffer-force table) with and without a cosine
body force, interleaved.

    python benchmarks/body_force_overhead.py [--steps 3000] [--repeats 3] [--threads 1]

Native backend, CPU platform, streaming integrator. Prints ms per MD step (median of the repeats)
without the body force, with it kicked at every collision (the default interval, 30 steps), and
kicked every MD step (interval 1), and the streaming integrator's selections per collision.
"""

import argparse
import time

import numpy as np

import openmm_mpc
from openmm_mpc.backends import native


def ms_per_step(scene, steps, threads):
    model = openmm_mpc.build_model(scene)
    simulation = model.create_simulation(platform="CPU", properties={"Threads": str(threads)})
    simulation.step(60)
    start = time.perf_counter()
    simulation.step(steps)
    elapsed = time.perf_counter() - start
    selections = native.as_native(simulation.integrator).getNumSelections()
    return 1000.0 * elapsed / steps, selections / ((steps + 60) / scene.collision.collision_interval)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=3000)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--threads", type=int, default=1)
    args = parser.parse_args()
    base = openmm_mpc.Scene.default_with_buffer_force()
    cases = {"no body force": base,
             "cosine, kicked every collision (30 steps)": base.replace(body_force=openmm_mpc.BodyForce(1.4e-3, "cosine")),
             "cosine, kicked every MD step": base.replace(body_force=openmm_mpc.BodyForce(1.4e-3, "cosine", 1))}
    times = {name: [] for name in cases}
    per_collision = {}
    for _ in range(args.repeats):
        for name, scene in cases.items():
            ms, per_collision[name] = ms_per_step(scene, args.steps, args.threads)
            times[name].append(ms)
    reference = np.median(times["no body force"])
    for name in cases:
        median = np.median(times[name])
        print(f"{name}: {median:.3f} ms/step ({median / reference:.2f}x), "
              f"{per_collision[name]:.2f} selections per collision")


if __name__ == "__main__":
    main()
