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
that shell, with the correction's shape); and the polymer in the same box fully atomistic, twice: with the plugin's
LJ at w = 1 everywhere (WeightedLJForce and the solute kernel, VerletIntegrator: what this script called the fully
atomistic box until the eighteenth session), and with the solvent's and the polymer–solvent LJ in one OpenMM
NonbondedForce (the issue's reference). f is the fraction of particles with w > 0 at the start. Each case is
timed as 'faster than' both.
"""

import argparse
import os
import sys
import time

import numpy as np

from openmm import unit

import openmm

import openmm_mpc
from openmm_mpc.buffer.motion_correction import MOTION_CORRECTION_SHAPES

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "examples"))
from polymer_in_sphere import (EPSILON, MOTION_CORRECTION_SHAPE, MOTION_CORRECTION_TIME, SIGMA,  # noqa: E402
                              bead_spring_polymer, following_region, polymer_scene, with_sphere_of)
import benchtools  # noqa: E402

NONBONDED = "polymer, fully atomistic box (OpenMM NonbondedForce)"
PLUGIN_ATOMISTIC = "polymer, fully atomistic box (the plugin's LJ at w = 1)"


def nonbonded_force_box(model, n_solute, threads):
    """A CPU Context of the fully atomistic ``model`` (its first ``n_solute`` particles the polymer) with its
    solvent's and the polymer–solvent LJ in one NonbondedForce (Lorentz–Berthelot, as the plugin), the polymer's
    own pair force as a CustomBondForce over its pairs with the same energy (its merged copy holds its cut; the
    CPU platform wants every nonbonded force to agree on a cutoff), its bonds as they are."""
    forces = []
    nonbonded = benchtools.plain_nonbonded(model.scene, model.system.getNumParticles())
    for i in range(n_solute):
        nonbonded.setParticleParameters(i, 0.0, SIGMA, EPSILON)
        for j in range(i + 1, n_solute):
            nonbonded.addException(i, j, 0.0, 1.0, 0.0)  # the polymer's own pairs are its own force's
    forces.append(nonbonded)
    for force in model.system.getForces():
        if isinstance(force, openmm.CustomNonbondedForce):
            pairs = openmm.CustomBondForce(force.getEnergyFunction())
            for k in range(force.getNumGlobalParameters()):
                pairs.addGlobalParameter(force.getGlobalParameterName(k), force.getGlobalParameterDefaultValue(k))
            for i in range(n_solute):
                for j in range(i + 1, n_solute):
                    pairs.addBond(i, j, [])
            forces.append(pairs)
        elif force.getName() != "WeightedLennardJones":
            forces.append(openmm.XmlSerializer.clone(force))
    return benchtools.context_for(model, benchtools.system_with(model, forces), threads)


def stepper_of(context):
    """step(n) of the context's integrator, holding the context alive."""
    return lambda steps: context.getIntegrator().step(steps)


def ms_per_step(step, steps):
    step(50)
    start = time.perf_counter()
    step(steps)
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
    cases[PLUGIN_ATOMISTIC] = lambda: openmm_mpc.solvate(
        system, topology, positions, scene=atomistic, geometry=openmm_mpc.SlabGeometry(scene.box.lengths[0], 0.0),
        sigma=SIGMA, epsilon=EPSILON, follow_interval=0)
    fractions = {name: float(np.mean(build().initial_weights > 0)) for name, build in cases.items()}
    steppers = {name: (lambda build=build: build().create_simulation(
        platform="CPU", properties={"Threads": str(args.threads)}).step) for name, build in cases.items()}
    steppers[NONBONDED] = lambda: stepper_of(nonbonded_force_box(cases[PLUGIN_ATOMISTIC](), system.getNumParticles(),
                                                                 args.threads))
    fractions[NONBONDED] = 1.0
    times = {name: [] for name in steppers}
    for _ in range(args.repeats):  # interleaved, so that a busy machine slows every case alike
        for name, stepper in steppers.items():
            times[name].append(ms_per_step(stepper(), args.steps))
    base = np.median(times["no solute"])
    nonbonded, plugin = np.median(times[NONBONDED]), np.median(times[PLUGIN_ATOMISTIC])
    for name, values in times.items():
        print(f"{name:62s} f = {fractions[name]:.3f}  {np.median(values):7.3f} ms/step  "
              f"({np.median(values) / base:.2f} x no solute; faster than fully atomistic: "
              f"{nonbonded / np.median(values):.2f} x NonbondedForce, {plugin / np.median(values):.2f} x the plugin's LJ)")


if __name__ == "__main__":
    main()
