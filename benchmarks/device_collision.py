"""The MPC collision in a Context: the device kernel (OpenCL) against the CPU collider, N ≈ 31,000.

    python benchmarks/device_collision.py [--repeats 5] [--steps 20]

The scene is native_collision.py's smaller box (14.0 × 10.5 × 10.5 nm, 31,417 particles, the default
collision with its MBS thermostat, a slab whose w > 0 part is a quarter of the box), colliding at
every step. Per platform (CPU with 2 threads; OpenCL in single, mixed and double precision) the time is
the extra wall time per MD step of a Context whose only force is the collision over the same Context
without it, blocks interleaved (benchtools.interleaved), medians; each timed block's kinetic T is
checked to stay within the band around 150 K. It prints one JSON line per platform with the key
``ms_per_collision``. On pocl (OpenCL on the CPU) these are CPU timings of another kind, not GPU
timings: only the correctness tests mean anything there.
"""

import json

import openmm
from openmm import unit

import benchtools
import openmm_mpc
from native_collision import BOXES, scene_for

PLATFORMS = (("CPU 2 threads", "CPU", {"Threads": "2"}), ("OpenCL single", "OpenCL", {"Precision": "single"}),
             ("OpenCL mixed", "OpenCL", {"Precision": "mixed"}), ("OpenCL double", "OpenCL", {"Precision": "double"}))


def context_on(model, system, platform, properties):
    integrator = openmm.VerletIntegrator(model.scene.run.time_step * unit.picosecond)
    context = openmm.Context(system, integrator, openmm.Platform.getPlatformByName(platform), properties)
    context.setPositions(model.positions)
    context.setVelocities(model.velocities)
    return context


def main():
    parser = benchtools.Parser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=benchtools.positive_int, default=5)
    parser.add_argument("--steps", type=benchtools.positive_int, default=20)
    args = parser.parse_args()
    scene = scene_for(BOXES[0])
    collision = scene.collision
    every_step = collision.replace(collision_interval=1,
                                   thermostat=collision.thermostat.replace(passes_between_collisions=0))
    model = openmm_mpc.build_model(scene.replace(collision=every_step))
    log = benchtools.TemperatureLog(scene.state.temperature)
    runs, kernels = {}, {}
    for label, platform, properties in PLATFORMS:
        for suffix, forces in (("no force", []), ("collision", [model.collision_force])):
            system = benchtools.system_with(model, forces, clone=True)
            context = context_on(model, system, platform, properties)
            runs[f"{label} {suffix}"] = benchtools.Run.of(context)
            if forces:
                kernels[label] = openmm_mpc.backends.native.kernels_in(context)["MPCCollision"]
    times = benchtools.interleaved(runs, args.steps, args.repeats, log, warmup=2)
    log.check()
    for label, kernel in kernels.items():
        extra = (times[f"{label} collision"] - times[f"{label} no force"]) / args.steps
        print(json.dumps({"platform": label, "kernel": kernel, "n_particles": scene.n_particles,
                          "ms_per_collision": round(1e3 * extra, 3),
                          "ms_per_step_without": round(1e3 * times[f"{label} no force"] / args.steps, 3)}))


if __name__ == "__main__":
    benchtools.run_main(main)
