"""Does particle order matter to the device kernels? Z-order (Morton) sorted against shuffled, one platform (issue 17).

    python benchmarks/device_order.py [--platform OpenCL] [--precision single] [--edge 28] [--repeats 5]

HOOMD-blue's maintainers name particles kept sorted along a space-filling curve as one likely reason
why HTMPC's MPCD is faster than theirs. OpenMM reorders atoms spatially only where a Context has a
cutoff nonbonded force of its own (NonbondedUtilities), which the coupled model does not: on a
device its particles stay in the order they were given, which diffusion scrambles. This measures
what that costs: the default scene's fluid (ρ* = 0.8, argon) in a cubic box of ``--edge`` nm (28:
448,000 particles), uniformly random positions, with the particles numbered (a) along the Z-order
curve of the 0.7 nm collision cells and (b) in a random permutation of that. For each order, on the
platform: the collision at every step (the default rule, its MBS thermostat), ms per collision over
the same Context without the force; and the weighted LJ force alone on a slab whose w > 0 part is
a quarter of the box, ms per evaluation. Interleaved, medians of ``--repeats``.

One JSON line per order with ``collision_ms`` and ``lj_ms``, then one with the ratios shuffled / sorted.
"""

import json
import numpy as np
import openmm
from openmm import unit

import benchtools
import openmm_mpc
from openmm_mpc import PeriodicBox, SlabGeometry
from openmm_mpc.backends import native


def morton(cells):
    """Z-order key of integer cell coordinates (N × 3, each < 2**10)."""
    key = np.zeros(len(cells), dtype=np.int64)
    for bit in range(10):
        for axis in range(3):
            key |= ((cells[:, axis] >> bit) & 1).astype(np.int64) << (3 * bit + axis)
    return key


def main():
    parser = benchtools.Parser(description=__doc__.splitlines()[0])
    parser.add_argument("--platform", default="OpenCL", choices=("OpenCL", "CUDA", "HIP"))
    parser.add_argument("--precision", default="single", choices=("single", "mixed", "double"))
    parser.add_argument("--edge", type=benchtools.positive_float, default=28.0, help="box edge, nm (a multiple of 0.7)")
    parser.add_argument("--repeats", type=benchtools.positive_int, default=5)
    parser.add_argument("--steps", type=benchtools.positive_int, default=5, help="collisions per timed block")
    args = parser.parse_args()
    default = openmm_mpc.Scene.formula_matched()
    box = (args.edge,) * 3
    geometry = SlabGeometry(0.25 * args.edge - 2 * default.geometry.buffer_width, default.geometry.buffer_width)
    scene = default.replace(box=PeriodicBox(*box), geometry=geometry, backend="native")
    collision = scene.collision.replace(collision_interval=1,
                                        thermostat=scene.collision.thermostat.replace(passes_between_collisions=0))
    scene = scene.replace(collision=collision)
    model = openmm_mpc.build_model(scene)
    rng = np.random.default_rng(5)
    n = scene.n_particles
    positions = rng.uniform(0, 1, (n, 3)) * np.array(box)
    velocities = model.velocities.value_in_unit(unit.nanometer / unit.picosecond)
    sorted_order = np.argsort(morton(np.floor(positions / scene.collision.cell_size).astype(np.int64)), kind="stable")
    orders = {"sorted": sorted_order, "shuffled": rng.permutation(sorted_order)}
    properties = {"Precision": args.precision}
    platform = openmm.Platform.getPlatformByName(args.platform)
    calls = {}
    for name, order in orders.items():
        contexts = {}
        for label, forces in (("bare", []), ("collision", [model.collision_force]),
                              ("lj", [native.weighted_lj_force(scene.lennard_jones, 0.05, geometry=scene.geometry)])):
            system = benchtools.system_with(model, forces, clone=label == "collision")
            context = openmm.Context(system, openmm.VerletIntegrator(scene.run.time_step), platform, properties)
            context.setPositions(positions[order])
            context.setVelocities(velocities[order])
            contexts[label] = context
        contexts["lj"].getState(getForces=True)
        calls[f"{name} bare"] = lambda c=contexts["bare"]: c.getIntegrator().step(args.steps)
        calls[f"{name} collision"] = lambda c=contexts["collision"]: c.getIntegrator().step(args.steps)
        calls[f"{name} lj"] = lambda c=contexts["lj"]: c.getState(getForces=True)
        for call in list(calls.values())[-3:]:
            call()  # compile, first lists
    names = list(calls)
    times = dict(zip(names, benchtools.interleaved_calls([calls[name] for name in names], args.repeats)))
    result = {}
    for name in orders:
        result[name] = {"collision_ms": 1e3 * (times[f"{name} collision"] - times[f"{name} bare"]) / args.steps,
                        "lj_ms": 1e3 * times[f"{name} lj"]}
        print(json.dumps({"order": name, "platform": args.platform, "precision": args.precision, "n_particles": n,
                          **{key: round(value, 2) for key, value in result[name].items()}}), flush=True)
    print(json.dumps({"ratio": "shuffled / sorted",
                      **{key: round(result["shuffled"][key] / result["sorted"][key], 3) for key in result["sorted"]}}))


if __name__ == "__main__":
    benchtools.run_main(main)
