"""The coupled model with every force on its device kernel against the same box fully atomistic, on one platform (issue 17).

    python benchmarks/device_scene.py [--platform OpenCL|CUDA] [--precision single|mixed|double]
                                      [--steps 90] [--repeats 3] [--warmup 600] [--million] [--cpu]

Cases, each ``openmm_mpc.Scene`` with the native backend:

- ``default``: ``Scene.default_with_buffer_force()`` (2,793 particles, f = 0.44 of them with w > 0);
- ``slab32k``: the 70 × 4.9 × 4.9 nm box of benchmarks/small_fraction.py (34,300 particles, about the
  32,000 the issue names) with a slab whose w > 0 part is f = 0.25 of the box length;
- ``--million``: a 140 × 18.9 × 18.9 nm box (1.02 million particles), f = 0.25.

Each coupled box is timed against the same box fully atomistic (w = 1 everywhere: the model builds
OpenMM's NonbondedForce, same cutoff) on the same platform and precision, in interleaved blocks of
``--steps`` steps (a whole number of collision intervals) after ``--warmup`` untimed steps with
velocity redraws (the LJ part melts from the lattice); medians of ``--repeats``. Every block must keep
its kinetic T within ±5% of 150 K (``benchtools``). On a device platform the model integrates every
particle every step (VerletIntegrator and a CMMotionRemover: the streaming integrator has no device
kernel yet). ``--cpu`` adds the coupled box on the CPU platform (streaming integrator, 2 threads) as
context: on pocl, an OpenCL device made of the same CPU cores, only that ratio means anything.

One JSON line per case: ``case``, ``platform``, ``precision``, ``n_particles``, ``f``, ``speedup``
(atomistic time per simulated ps over the coupled box's), ``target`` (0.8 / f), both times in ms per
simulated ps, ``ms_per_ps_floor`` (the coupled box without its LJ force: integration, collisions,
buffer force, momentum removal), ``cpu_ms_per_ps`` with ``--cpu``, and ``kernels`` (what each force
of the coupled box ran).
"""

import json

import numpy as np
import openmm

import benchtools
import openmm_mpc
from openmm_mpc import PeriodicBox, SlabGeometry
from openmm_mpc.backends import native


def cases(args):
    """(name, coupled scene) of each case."""
    default = openmm_mpc.Scene.default_with_buffer_force().replace(backend="native")
    out = [("default", default)]
    buffer_width = default.geometry.buffer_width
    boxes = [("slab32k", (70.0, 4.9, 4.9))] + ([("million", (140.0, 18.9, 18.9))] if args.million else [])
    for name, box in boxes:
        geometry = SlabGeometry(0.25 * box[0] - 2 * buffer_width, buffer_width)
        out.append((name, openmm_mpc.Scene.formula_matched().replace(box=PeriodicBox(*box), geometry=geometry, backend="native")))
    return out


def run_of(scene, platform, properties):
    """A benchtools.Run of the scene's model on ``platform``, and the kernels its forces ran."""
    simulation = openmm_mpc.build_model(scene).create_simulation(platform, properties)
    return benchtools.Run.of(simulation), native.kernels_in(simulation.context)


def floor_of(scene, platform, properties):
    """The coupled box without its LJ force (integration, collisions, buffer force, momentum removal), on ``platform``."""
    model = openmm_mpc.build_model(scene)
    simulation = model.create_simulation(platform, properties)  # settles the integrator for the platform
    system = openmm.XmlSerializer.clone(model.system)
    for index in reversed(range(system.getNumForces())):
        if system.getForce(index).getName() == "WeightedLennardJones":
            system.removeForce(index)
    integrator = openmm.XmlSerializer.clone(simulation.integrator)
    context = openmm.Context(system, integrator, openmm.Platform.getPlatformByName(platform), properties)
    context.setPositions(model.positions)
    context.setVelocities(model.velocities)
    return benchtools.Run.of(context)


def measure(name, scene, args, log):
    properties = {"Precision": args.precision}
    atomistic = scene.replace(geometry=SlabGeometry(scene.box.lengths[0], 0.0), buffer_force_table=None)
    runs, kernels = {}, {}
    runs["atomistic"], _ = run_of(atomistic, args.platform, properties)
    runs["coupled"], kernels = run_of(scene, args.platform, properties)
    if args.cpu:
        runs["coupled CPU"], _ = run_of(scene, "CPU", {"Threads": "2"})
    for run in runs.values():
        benchtools.thermalize(run, scene.state.temperature, rounds=args.rounds, steps=args.warmup // (args.rounds + 1))
    runs["floor"] = floor_of(scene, args.platform, properties)  # no LJ: it has nothing to melt
    seconds = benchtools.interleaved({f"{name} {key}": run for key, run in runs.items()}, args.steps, args.repeats, log)
    per_ps = {key.split(" ", 1)[1]: 1e3 * value / (args.steps * scene.run.time_step) for key, value in seconds.items()}
    positions = openmm_mpc.build_model(scene).positions.value_in_unit(openmm.unit.nanometer)
    fraction = float(np.mean(scene.geometry.switching_weight(positions, scene.box.lengths) > 0))
    line = {"case": name, "platform": args.platform, "precision": args.precision, "n_particles": scene.n_particles,
            "f": round(fraction, 3), "speedup": round(per_ps["atomistic"] / per_ps["coupled"], 3),
            "target": round(0.8 / fraction, 2), "ms_per_ps_coupled": round(per_ps["coupled"], 2),
            "ms_per_ps_atomistic": round(per_ps["atomistic"], 2), "ms_per_ps_floor": round(per_ps["floor"], 2),
            "kernels": kernels}
    if args.cpu:
        line["cpu_ms_per_ps"] = round(per_ps["coupled CPU"], 2)
    print(json.dumps(line), flush=True)


def main():
    parser = benchtools.Parser(description=__doc__.splitlines()[0])
    parser.add_argument("--platform", default="OpenCL", choices=("OpenCL", "CUDA", "HIP"))
    parser.add_argument("--precision", default="single", choices=("single", "mixed", "double"))
    parser.add_argument("--steps", type=benchtools.positive_int, default=90, help="MD steps per timed block")
    parser.add_argument("--repeats", type=benchtools.positive_int, default=3)
    parser.add_argument("--warmup", type=benchtools.positive_int, default=600, help="untimed steps per system")
    parser.add_argument("--rounds", type=benchtools.positive_int, default=3, help="velocity redraws in the warm-up")
    parser.add_argument("--million", action="store_true", help="also the 1.02-million-particle box")
    parser.add_argument("--cpu", action="store_true", help="also time the coupled box on the CPU platform")
    args = parser.parse_args()
    log = benchtools.TemperatureLog(openmm_mpc.Scene.formula_matched().state.temperature)
    for name, scene in cases(args):
        measure(name, scene, args, log)
    log.check()


if __name__ == "__main__":
    benchtools.run_main(main)
