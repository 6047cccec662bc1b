"""Cost of each part of one MD step and of one collision, reference backend, default scene.

Prints ms per call (median of repeats) and ratios against plain OpenMM (NonbondedForce LJ on the
same particles, fully atomistic) measured in the same run. CPU platform, 2 threads by default.
The scene is ``openmm_mpc.Scene.default()`` on the reference backend.

The MD costs are blocks of ``--steps`` steps, interleaved across the systems: each force of the
coupled model alone in a Context (and no force), every block started from the same state of the
coupled run after ``--warmup`` steps (the forces alone have no thermostat, and MPC particles
streaming into the slab without collisions build up overlaps); plain NonbondedForce on all
particles, every block started from the lattice melted at T (``benchtools.thermalize``); and the
coupled Simulation itself, which runs on. Every timed block must keep
the kinetic temperature within ±5% of 150 K (``benchtools``: why that band); a system that leaves
it is named and the script exits with status 1.

    python benchmarks/reference_costs.py [--threads 2] [--repeats 7] [--steps 100] [--quick]

``--quick``: 3 repeats.
"""

import json
import time

import numpy as np
import openmm
from openmm import unit

import benchtools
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


def floor_table_gb_force(scene, bins=2000):
    """The CustomGBForce alternative: w = table(floor(x/h)) computed per particle inside the force.

    With the scene's force cap (constant force below ``cap_distance``, as in the weighted LJ force):
    without it, particles that overlap when they stream into the slab make the run diverge.
    """
    lj = scene.lennard_jones
    cap = lj.cap_distance
    s6 = (lj.sigma / cap) ** 6
    cap_energy, cap_force = 4 * lj.epsilon * (s6 * s6 - s6), 24 * lj.epsilon * (2 * s6 * s6 - s6) / cap
    force = openmm.CustomGBForce()
    force.addComputedValue("dummy", "0", openmm.CustomGBForce.ParticlePair)
    force.addComputedValue("w", "wtab(floor(xw/h)); xw = x - lx*floor(x/lx)", openmm.CustomGBForce.SingleParticle)
    force.addEnergyTerm("w1*w2*select(step(r - cap), 4*eps*(s6*s6 - s6), cap_u + cap_f*(cap - r)); s6 = (sig/r)^6",
                        openmm.CustomGBForce.ParticlePair)
    grid = (np.arange(bins + 1) + 0.5) * scene.box.lengths[0] / bins
    force.addTabulatedFunction("wtab", openmm.Discrete1DFunction(scene.geometry.switching_weight(scene.geometry.points_at(grid), scene.box.lengths)))
    for name, value in (("h", scene.box.lengths[0] / bins), ("lx", scene.box.lengths[0]), ("eps", lj.epsilon),
                        ("sig", lj.sigma), ("cap", cap), ("cap_u", cap_energy), ("cap_f", cap_force)):
        force.addGlobalParameter(name, value)
    force.setNonbondedMethod(openmm.CustomGBForce.CutoffPeriodic)
    force.setCutoffDistance(lj.cutoff)
    for _ in range(scene.n_particles):
        force.addParticle([])
    return force


def main():
    parser = benchtools.Parser(description=__doc__.splitlines()[0])
    parser.add_argument("--threads", type=benchtools.positive_int, default=2)
    parser.add_argument("--repeats", type=benchtools.positive_int, default=7)
    parser.add_argument("--steps", type=benchtools.positive_int, default=100, help="MD steps per timed block")
    parser.add_argument("--warmup", type=benchtools.positive_int, default=500, help="untimed steps of the coupled run")
    parser.add_argument("--json", help="also write the results to this file")
    parser.add_argument("--quick", action="store_true", help="3 repeats")
    args = parser.parse_args()
    if args.quick:
        args.repeats = 3
    scene = openmm_mpc.Scene.default().replace(backend="reference")
    model = openmm_mpc.build_model(scene)
    simulation = model.create_simulation(properties={"Threads": str(args.threads)})
    simulation.step(args.warmup)
    context = simulation.context
    state = context.getState(getPositions=True, getVelocities=True)
    positions = state.getPositions(asNumpy=True).value_in_unit(unit.nanometer)
    velocities = state.getVelocities(asNumpy=True).value_in_unit(unit.nanometer / unit.picosecond)

    alone = {"nonbonded_lj": [benchtools.plain_nonbonded(scene)], "weighted_lj": [model.lj_force],
             "buffer_force": [model.buffer_force.force], "empty": [],
             "custom_gb_floor_table": [floor_table_gb_force(scene)]}
    runs, reset = {}, {}
    for name, forces in alone.items():
        system = benchtools.system_with(model, forces, clone=True)
        if name == "nonbonded_lj":  # all particles interact: from the lattice, melted at T (see benchtools)
            part = benchtools.context_for(model, system, args.threads)
            benchtools.thermalize(benchtools.Run.of(part), scene.state.temperature)
            start = part.getState(getPositions=True, getVelocities=True)
        else:
            part = benchtools.context_for(model, system, args.threads, positions, velocities)
            start = state
        runs[name] = benchtools.Run.of(part)
        reset[name] = lambda part=part, start=start: part.setState(start)
    runs["coupled"] = benchtools.Run.of(simulation)
    log = benchtools.TemperatureLog(scene.state.temperature)
    times = benchtools.interleaved(runs, args.steps, args.repeats, log, reset=reset)
    results = {"n_particles": scene.n_particles, "threads": args.threads}
    for name, seconds in times.items():
        results[f"{name}_step_ms"] = seconds / args.steps * 1e3
    results["get_state_ms"] = median_ms(lambda: context.getState(getPositions=True, getVelocities=True), args.repeats, 20)
    results["collision_numpy_ms"] = median_ms(lambda: collide(positions, velocities, model.masses, scene.box.lengths,
                                                              scene.collision, 1, 5, geometry=scene.geometry,
                                                              kT=scene.kT), args.repeats, 5)
    results["set_velocities_ms"] = median_ms(lambda: context.setVelocities(velocities), args.repeats, 20)
    sink = model.driver.weight_sinks[0]
    weights = scene.geometry.switching_weight(positions, scene.box.lengths)
    changed = np.nonzero((weights > 0) & (weights < 1))[0]
    results["buffer_particles"] = int(changed.size)
    results["weight_refresh_ms"] = median_ms(lambda: sink.update(weights, changed, context), args.repeats, 5)
    results["coupled_over_nonbonded"] = results["coupled_step_ms"] / results["nonbonded_lj_step_ms"]
    results["weighted_lj_over_nonbonded"] = results["weighted_lj_step_ms"] / results["nonbonded_lj_step_ms"]
    results["custom_gb_over_weighted_lj"] = results["custom_gb_floor_table_step_ms"] / results["weighted_lj_step_ms"]
    for key, value in results.items():
        print(f"{key:32s} {value:.4g}" if isinstance(value, float) else f"{key:32s} {value}")
    log.check()
    if args.json:
        with open(args.json, "w") as stream:
            json.dump(results, stream, indent=2)


if __name__ == "__main__":
    benchtools.run_main(main)
