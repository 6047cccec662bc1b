"""What a solute costs: the polymer example's scene with and without its polymer, and against the
same polymer in a fully atomistic box, interleaved.

    python benchmarks/solute_overhead.py [--steps 1000] [--repeats 3] [--threads 1]
        [--sphere validation/scenes/polymer_sphere_2p3.toml --motion-correction-time 0.4
         [--motion-correction-shape table]]

Native backend, CPU platform. The example's sphere is R = 2.3 nm (2.0 nm before the fourteenth
session: ``validation/scenes/polymer_sphere_tight.toml``). Prints ms per MD step (median of the
repeats) for the bare solvent; the solvated polymer with the region fixed (follow_interval 0),
following every 10, every 50 and every step; the example's region (every 50 steps, the buffer force
without a net push and with its motion correction); the polymer in a smaller sphere (R = 1.4 nm,
following every 10 and every 50 steps); with ``--sphere TOML --motion-correction-time TAU``, the
example's region in that scene's sphere and table (same box and fluid; TAU in ps, calibrated for
that shell, with the correction's shape); and the polymer in the same box fully atomistic (the solvent's LJ an OpenMM
NonbondedForce). f is the fraction of particles with w > 0 at the start.
"""

import argparse
import os
import sys
import time

import numpy as np

from openmm import unit

import openmm_mpc
from openmm_mpc.buffer.motion_correction import MOTION_CORRECTION_SHAPES

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "examples"))
from polymer_in_sphere import (EPSILON, MOTION_CORRECTION_SHAPE, MOTION_CORRECTION_TIME, SIGMA,  # noqa: E402
                              bead_spring_polymer, following_region, polymer_scene, with_sphere_of)


def ms_per_step(model, steps, threads):
    simulation = model.create_simulation(platform="CPU", properties={"Threads": str(threads)})
    simulation.step(50)
    start = time.perf_counter()
    simulation.step(steps)
    return 1e3 * (time.perf_counter() - start) / steps


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=1000)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--sphere", metavar="TOML", help="a scene whose sphere and table to time as well")
    parser.add_argument("--motion-correction-time", type=float, default=MOTION_CORRECTION_TIME.value_in_unit(
                        unit.picosecond), metavar="PS", help="the motion correction for --sphere's shell, ps (default "
                        "the example's)")
    parser.add_argument("--motion-correction-shape", choices=MOTION_CORRECTION_SHAPES, default=MOTION_CORRECTION_SHAPE,
                        help="its field's shape (default the example's)")
    args = parser.parse_args()
    if args.motion_correction_time < 0:
        parser.error("--motion-correction-time must be >= 0 ps")
    scene = polymer_scene(args.steps).replace(backend="native")
    system, topology, positions = bead_spring_polymer()
    cases = {"no solute": lambda: openmm_mpc.build_model(scene)}
    for interval in (0, 10, 50, 1):
        cases[f"polymer, follow_interval {interval}"] = lambda k=interval: openmm_mpc.solvate(
            system, topology, positions, scene=scene, sigma=SIGMA, epsilon=EPSILON, follow_interval=k)
    example = scene.replace(region_change=following_region(system.getNumParticles()))
    cases["polymer, follow_interval 50, no net push, motion correction"] = lambda: openmm_mpc.solvate(
        system, topology, positions, scene=example, sigma=SIGMA, epsilon=EPSILON, follow_interval=0)
    if args.sphere:
        try:
            sphere = with_sphere_of(scene, args.sphere)
        except ValueError as error:
            parser.error(f"--sphere: {error}")
        sphere = sphere.replace(region_change=openmm_mpc.FollowAtoms(
            range(system.getNumParticles()), 50, remove_buffer_net_force=True,
            motion_correction_time=args.motion_correction_time, motion_correction_shape=args.motion_correction_shape))
        radius = sphere.geometry.atomistic_radius
        cases[f"polymer, sphere R = {radius:g} nm, the example's region"] = lambda: openmm_mpc.solvate(
            system, topology, positions, scene=sphere, sigma=SIGMA, epsilon=EPSILON, follow_interval=0)
    small = polymer_scene(args.steps).replace(backend="native", buffer_force_table=None, buffer_core_reach=0.0,
                                                geometry=openmm_mpc.SphereGeometry(1.4, 0.7))
    for interval in (10, 50):
        cases[f"polymer, sphere R = 1.4 nm (no table), follow_interval {interval}"] = lambda k=interval: openmm_mpc.solvate(
            system, topology, positions, scene=small, sigma=SIGMA, epsilon=EPSILON, follow_interval=k)
    atomistic = scene.replace(buffer_force_table=None, buffer_core_reach=0.0)
    cases["polymer, fully atomistic box"] = lambda: openmm_mpc.solvate(
        system, topology, positions, scene=atomistic, geometry=openmm_mpc.SlabGeometry(scene.box.lengths[0], 0.0),
        sigma=SIGMA, epsilon=EPSILON, follow_interval=0)
    fractions = {name: float(np.mean(build().initial_weights > 0)) for name, build in cases.items()}
    times = {name: [] for name in cases}
    for _ in range(args.repeats):  # interleaved, so that a busy machine slows every case alike
        for name, build in cases.items():
            times[name].append(ms_per_step(build(), args.steps, args.threads))
    base = np.median(times["no solute"])
    atomistic_time = np.median(times["polymer, fully atomistic box"])
    for name, values in times.items():
        print(f"{name:62s} f = {fractions[name]:.3f}  {np.median(values):7.3f} ms/step  "
              f"({np.median(values) / base:.2f} x no solute, {atomistic_time / np.median(values):.2f} x faster than "
              f"fully atomistic)")


if __name__ == "__main__":
    main()
