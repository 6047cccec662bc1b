"""Speed-up of the coupled box over the same box fully atomistic, at small atomistic fractions (issue 16).

    python benchmarks/small_fraction.py [--quick] [--large] [--threads 2] [--steps 90] [--repeats 3]

Every system is ``openmm_mpc.Scene.formula_matched()`` (argon-like LJ at ρ* = 0.8, T = 150 K, MPC cells of
0.7 nm, collisions every 30 steps of 0.01 ps with the MBS thermostat and its passes, 1.4 nm buffers,
native backend, CPU platform) with the box and the region changed (``scene.replace``):

- slab: box 70 × 4.9 × 4.9 nm (34,300 particles); the w > 0 slab (atomistic part plus both
  buffers) is a fraction f = 0.05, 0.1, 0.25, 0.5 of the box length;
- sphere: box 11.9 nm cubed (34,400 particles); the w > 0 ball (radius R + 1.4 nm) holds a fraction
  f = 0.05, 0.1, 0.25 of the volume (f = 0.5 would need a ball wider than half the box).

``--large`` adds the same boxes with every edge doubled (8 × the particles, about 275,000).
For each box the fully atomistic version (OpenMM NonbondedForce, same cutoff, NVE; its velocities
redrawn at T during the warm-up until the lattice has melted) and, for each f, the coupled box with the
streaming integrator (``run.mpc_streaming``, the default) and with the old integration
(VerletIntegrator for every particle and a CMMotionRemover) are timed in blocks of ``--steps`` steps
(a whole number of collision intervals) after ``--warmup`` untimed steps (velocities redrawn at T
``--rounds`` times on the way: the LJ part melts from the lattice), the blocks interleaved, ``--repeats`` times; medians.
Every timed block must keep its kinetic temperature within ±5% of 150 K (``benchtools``).

One JSON line per case: ``case`` "speedup", ``geometry``, ``f`` (the fraction with w > 0), ``n_particles``,
``speedup`` (atomistic time per simulated ps over the streaming coupled box's), ``speedup_verlet``
(the same for the old integration), ``target`` (0.8 / f), the three times in ms per simulated ps, and
``active_fraction`` and ``forced_fraction`` (the streaming integrator's active particles — integrated every
step or brought current for the thermostat passes — and those of them that may feel a force, at its
last selection, over N).

Then, per box, the floor: the f = 0.05 coupled box without its LJ force (what is left: integration,
weights, buffer force, collisions), old and new, in ns per MPC particle (w = 0 at the start) per MD
step, from interleaved blocks of 10 × ``--steps`` steps: ``case`` "floor", ``floor_verlet_ns``, ``floor_streaming_ns``, ``ratio`` (old over new).

``--quick``: the 34,000-particle boxes, 60-step blocks, 3 repeats, 600 warm-up steps with 3 velocity
redraws (under 3 minutes on 2 quiet cores).
"""

import json

import numpy as np
import openmm
from openmm import unit

import benchtools
import openmm_mpc
from openmm_mpc import PeriodicBox, SlabGeometry, SphereGeometry

SLAB_FRACTIONS = (0.05, 0.1, 0.25, 0.5)
SPHERE_FRACTIONS = (0.05, 0.1, 0.25)
#: (geometry, box edges in nm) of the boxes at the base size; --large doubles every edge.
BOXES = (("slab", (70.0, 4.9, 4.9)), ("sphere", (11.9, 11.9, 11.9)))


def region(kind, fraction, box, buffer_width):
    """The slab or sphere whose w > 0 part is ``fraction`` of the box (length or volume)."""
    if kind == "slab":
        width = fraction * box[0] - 2 * buffer_width
        if width <= 0:
            raise ValueError(f"f = {fraction}: the w > 0 slab of a {box[0]} nm box is narrower than both buffers")
        return SlabGeometry(width, buffer_width)
    outer = (3 * fraction * np.prod(box) / (4 * np.pi)) ** (1 / 3)
    if outer - buffer_width <= 0 or outer > 0.5 * min(box):
        raise ValueError(f"f = {fraction}: no sphere of buffer {buffer_width} nm holds it in a {box} nm box")
    return SphereGeometry(outer - buffer_width, buffer_width)


def without_lj(model, threads, streaming):
    """A Context of the model's system without its weighted LJ force, with the model's integrator."""
    system = openmm.XmlSerializer.clone(model.system)
    for index in reversed(range(system.getNumForces())):
        if system.getForce(index).getName() == "WeightedLennardJones":
            system.removeForce(index)
    integrator = model.integrator()
    assert streaming == (not isinstance(integrator, openmm.VerletIntegrator))
    context = openmm.Context(system, integrator, openmm.Platform.getPlatformByName("CPU"), {"Threads": str(threads)})
    context.setPositions(model.positions)
    context.setVelocities(model.velocities)
    return benchtools.Run(context, integrator.step)


def measure_box(kind, box, args, log):
    default = openmm_mpc.Scene.formula_matched()
    buffer_width = default.geometry.buffer_width
    base = default.replace(box=PeriodicBox(*box), backend="native")
    fractions = SLAB_FRACTIONS if kind == "slab" else SPHERE_FRACTIONS
    properties = {"Threads": str(args.threads)}
    plain = base.replace(geometry=SlabGeometry(box[0], 0.0))  # w = 1 everywhere: the model builds a NonbondedForce
    atomistic = f"{kind} atomistic"
    runs = {atomistic: benchtools.Run.of(openmm_mpc.build_model(plain).create_simulation(properties=properties))}
    benchtools.thermalize(runs[atomistic], base.state.temperature, rounds=args.rounds)
    integrators, floor_runs, n_mpc = {}, {}, 0
    for fraction in fractions:
        for streaming in (True, False):
            scene = base.replace(geometry=region(kind, fraction, box, buffer_width), mpc_streaming=streaming)
            model = openmm_mpc.build_model(scene)
            simulation = model.create_simulation(properties=properties)
            name = f"{kind} f={fraction} {'streaming' if streaming else 'verlet'}"
            runs[name] = benchtools.Run.of(simulation)
            # The LJ part melts from the lattice and releases heat that only the MPC cells' thermostat
            # takes out: velocities redrawn at T during the warm-up, as for the atomistic box.
            benchtools.thermalize(runs[name], base.state.temperature, rounds=args.rounds,
                                  steps=args.warmup // (args.rounds + 1))
            integrators[name] = simulation.integrator
            if fraction == fractions[0]:
                floor_runs["streaming" if streaming else "verlet"] = without_lj(model, args.threads, streaming)
                positions = model.positions.value_in_unit(unit.nanometer)
                n_mpc = int(np.sum(scene.geometry.switching_weight(positions, scene.box.lengths) == 0))
    n = base.n_particles
    seconds = benchtools.interleaved(runs, args.steps, args.repeats, log)
    per_ps = {name: 1e3 * value / (args.steps * base.run.time_step) for name, value in seconds.items()}
    for fraction in fractions:
        streaming, verlet = per_ps[f"{kind} f={fraction} streaming"], per_ps[f"{kind} f={fraction} verlet"]
        print(json.dumps({"case": "speedup", "geometry": kind, "f": fraction, "n_particles": n,
                          "speedup": round(per_ps[atomistic] / streaming, 3),
                          "speedup_verlet": round(per_ps[atomistic] / verlet, 3), "target": round(0.8 / fraction, 2),
                          "ms_per_ps_atomistic": round(per_ps[atomistic], 2),
                          "ms_per_ps_streaming": round(streaming, 2), "ms_per_ps_verlet": round(verlet, 2),
                          "active_fraction": round(integrators[f"{kind} f={fraction} streaming"].getNumActiveParticles() / n, 4),
                          "forced_fraction": round(integrators[f"{kind} f={fraction} streaming"].getNumForcedParticles() / n, 4)}),
              flush=True)
    # Ten times longer blocks than the coupled boxes' (they are cheap): a block then holds 20 collisions,
    # not 2, and the collision is most of the streaming floor.
    names, floor_steps = list(floor_runs), 10 * args.steps
    times = benchtools.interleaved_calls([lambda run=floor_runs[name]: run.step(floor_steps) for name in names],
                                         args.repeats)
    floor = {name: 1e9 * value / (floor_steps * n_mpc) for name, value in zip(names, times)}
    print(json.dumps({"case": "floor", "geometry": kind, "f": fractions[0], "n_particles": n, "n_mpc": n_mpc,
                      "floor_verlet_ns": round(floor["verlet"], 2), "floor_streaming_ns": round(floor["streaming"], 3),
                      "ratio": round(floor["verlet"] / floor["streaming"], 1)}), flush=True)


def main():
    parser = benchtools.Parser(description=__doc__.splitlines()[0])
    parser.add_argument("--threads", type=benchtools.positive_int, default=2)
    parser.add_argument("--steps", type=benchtools.positive_int, default=90, help="MD steps per timed block")
    parser.add_argument("--repeats", type=benchtools.positive_int, default=3)
    parser.add_argument("--warmup", type=benchtools.positive_int, default=1500,
                        help="untimed steps of each coupled box (its LJ part melts from the lattice)")
    parser.add_argument("--rounds", type=benchtools.positive_int, default=10,
                        help="velocity redraws at T during each warm-up (benchtools.thermalize)")
    parser.add_argument("--large", action="store_true", help="also the boxes with every edge doubled")
    parser.add_argument("--quick", action="store_true", help="60-step blocks, 600 warm-up steps, 3 redraws, no --large")
    args = parser.parse_args()
    if args.quick:
        args.steps, args.warmup, args.rounds, args.large = 60, 600, 3, False
    log = benchtools.TemperatureLog(openmm_mpc.Scene.formula_matched().state.temperature)
    for scale in (1, 2) if args.large else (1,):
        for kind, box in BOXES:
            measure_box(kind, tuple(scale * edge for edge in box), args, log)
    log.check()


if __name__ == "__main__":
    benchtools.run_main(main)
