"""Cost of each part of one MD step and of one collision, reference backend, default scene.

Prints ms per call (median of repeats) and ratios against plain OpenMM (NonbondedForce LJ on the
same particles, fully atomistic) measured in the same run. CPU platform, 2 threads by default.

    python benchmarks/reference_costs.py [--threads 2] [--repeats 7]
"""

import argparse
import json
import time

import numpy as np
import openmm
from openmm import unit

import openmm_mpc
from openmm_mpc.backends.reference.collision import collide


def median_ms(function, repeats, inner=1):
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(inner):
            function()
        times.append((time.perf_counter() - start) / inner * 1e3)
    return float(np.median(times))


def context_with(model, forces, threads):
    system = openmm.System()
    system.setDefaultPeriodicBoxVectors(*model.system.getDefaultPeriodicBoxVectors())
    for index in range(model.system.getNumParticles()):
        system.addParticle(model.system.getParticleMass(index))
    for force in forces:
        system.addForce(openmm.XmlSerializer.clone(force))
    context = openmm.Context(system, openmm.VerletIntegrator(0.01), openmm.Platform.getPlatformByName("CPU"),
                             {"Threads": str(threads)})
    context.setPositions(model.positions)
    context.setVelocities(model.velocities)
    return context


def plain_nonbonded(scene):
    lj = scene.lennard_jones
    force = openmm.NonbondedForce()
    force.setNonbondedMethod(openmm.NonbondedForce.CutoffPeriodic)
    force.setCutoffDistance(lj.cutoff)
    force.setUseDispersionCorrection(False)
    for _ in range(scene.n_particles):
        force.addParticle(0.0, lj.sigma, lj.epsilon)
    return force


def floor_table_gb_force(scene, bins=2000):
    """The CustomGBForce alternative: w = table(floor(x/h)) computed per particle inside the force."""
    lj = scene.lennard_jones
    force = openmm.CustomGBForce()
    force.addComputedValue("dummy", "0", openmm.CustomGBForce.ParticlePair)
    force.addComputedValue("w", "wtab(floor(xw/h)); xw = x - lx*floor(x/lx)", openmm.CustomGBForce.SingleParticle)
    force.addEnergyTerm("w1*w2*4*eps*((sig/r)^12 - (sig/r)^6)", openmm.CustomGBForce.ParticlePair)
    grid = (np.arange(bins + 1) + 0.5) * scene.box.lengths[0] / bins
    force.addTabulatedFunction("wtab", openmm.Discrete1DFunction(scene.geometry.switching_weight(grid, scene.box.lengths[0])))
    for name, value in (("h", scene.box.lengths[0] / bins), ("lx", scene.box.lengths[0]), ("eps", lj.epsilon),
                        ("sig", lj.sigma)):
        force.addGlobalParameter(name, value)
    force.setNonbondedMethod(openmm.CustomGBForce.CutoffPeriodic)
    force.setCutoffDistance(lj.cutoff)
    for _ in range(scene.n_particles):
        force.addParticle([])
    return force


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--steps", type=int, default=100, help="MD steps per timed repeat")
    parser.add_argument("--json", help="also write the results to this file")
    args = parser.parse_args()
    scene = openmm_mpc.Scene.default().replace(backend="reference")
    model = openmm_mpc.build_model(scene)
    steps = args.steps

    def step_ms(context):
        """ms per MD step from the initial state (reset before each repeat: no driver keeps these stable)."""
        def run():
            context.setPositions(model.positions)
            context.setVelocities(model.velocities)
            context.getIntegrator().step(steps)
        return median_ms(run, args.repeats) / steps

    results = {"n_particles": scene.n_particles, "threads": args.threads}
    results["nonbonded_lj_step_ms"] = step_ms(context_with(model, [plain_nonbonded(scene)], args.threads))
    results["weighted_lj_step_ms"] = step_ms(context_with(model, [model.lj_force], args.threads))
    results["buffer_force_step_ms"] = step_ms(context_with(model, [model.buffer_force.force], args.threads))
    results["empty_step_ms"] = step_ms(context_with(model, [], args.threads))
    results["custom_gb_floor_table_step_ms"] = step_ms(context_with(model, [floor_table_gb_force(scene)], args.threads))

    simulation = model.create_simulation(properties={"Threads": str(args.threads)})
    simulation.step(200)
    context = simulation.context
    state = context.getState(getPositions=True, getVelocities=True)
    positions = state.getPositions(asNumpy=True).value_in_unit(unit.nanometer)
    velocities = state.getVelocities(asNumpy=True).value_in_unit(unit.nanometer / unit.picosecond)
    results["get_state_ms"] = median_ms(lambda: context.getState(getPositions=True, getVelocities=True), args.repeats, 20)
    results["collision_numpy_ms"] = median_ms(lambda: collide(positions, velocities, model.masses, scene.box.lengths,
                                                              scene.collision, 1, 5, geometry=scene.geometry,
                                                              kT=scene.kT), args.repeats, 5)
    results["set_velocities_ms"] = median_ms(lambda: context.setVelocities(velocities), args.repeats, 20)
    sink = model.driver.weight_sinks[0]
    weights = scene.geometry.switching_weight(positions[:, 0], scene.box.lengths[0])
    changed = np.nonzero((weights > 0) & (weights < 1))[0]
    results["buffer_particles"] = int(changed.size)
    results["weight_refresh_ms"] = median_ms(lambda: sink.update(weights, changed, context), args.repeats, 5)

    start = time.perf_counter()
    simulation.step(steps * args.repeats)
    results["coupled_step_ms"] = (time.perf_counter() - start) / (steps * args.repeats) * 1e3
    results["coupled_over_nonbonded"] = results["coupled_step_ms"] / results["nonbonded_lj_step_ms"]
    results["weighted_lj_over_nonbonded"] = results["weighted_lj_step_ms"] / results["nonbonded_lj_step_ms"]
    results["custom_gb_over_weighted_lj"] = results["custom_gb_floor_table_step_ms"] / results["weighted_lj_step_ms"]
    for key, value in results.items():
        print(f"{key:32s} {value:.4g}" if isinstance(value, float) else f"{key:32s} {value}")
    if args.json:
        with open(args.json, "w") as stream:
            json.dump(results, stream, indent=2)


if __name__ == "__main__":
    main()
