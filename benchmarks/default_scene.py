"""Steps per second of the default scene on both backends, against plain OpenMM in the same run.

Every system is ``openmm_mpc.Scene.default()`` (2,793 particles, T = 150 K) or a variant of it
made with ``scene.replace``:

- reference and native backend, the default scene as it is;
- native without the thermostat's passes between collisions;
- plain OpenMM: the same particles fully atomistic (the slab covers the box, so the model builds a
  stock NonbondedForce and no driver), NVE.

Each system warms up (``--warmup`` steps; the plain box, which has no thermostat, has its
velocities redrawn at T ten times 50 steps apart first, see ``benchtools.thermalize``),
then blocks of ``--steps`` steps are timed interleaved across the systems, ``--repeats`` times;
medians are printed with their ratios to plain OpenMM. Every timed block must keep its kinetic
temperature within ±5% of 150 K (``benchtools``: why that band); a system that leaves it is named
and the script exits with status 1.

    python benchmarks/default_scene.py [--steps 1000] [--repeats 5] [--threads 2] [--quick]

``--quick``: 300 steps × 3 repeats.
"""

import benchtools
import openmm_mpc
from openmm_mpc import SlabGeometry


def simulation_of(scene, threads):
    return benchtools.Run.of(openmm_mpc.build_model(scene).create_simulation(properties={"Threads": str(threads)}))


def main():
    parser = benchtools.Parser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=benchtools.positive_int, default=1000, help="MD steps per timed block")
    parser.add_argument("--repeats", type=benchtools.positive_int, default=5)
    parser.add_argument("--threads", type=benchtools.positive_int, default=2)
    parser.add_argument("--warmup", type=benchtools.positive_int, default=500, help="untimed steps first")
    parser.add_argument("--quick", action="store_true", help="300 steps x 3 repeats")
    args = parser.parse_args()
    if args.quick:
        args.steps, args.repeats = 300, 3
    scene = openmm_mpc.Scene.default()
    no_passes = scene.collision.replace(thermostat=scene.collision.thermostat.replace(passes_between_collisions=0))
    runs = {"reference": simulation_of(scene.replace(backend="reference"), args.threads),
            "native": simulation_of(scene.replace(backend="native"), args.threads),
            "native, no passes": simulation_of(scene.replace(backend="native", collision=no_passes), args.threads),
            "plain NonbondedForce": simulation_of(scene.replace(geometry=SlabGeometry(scene.box.lengths[0], 0.0)),
                                                  args.threads)}
    for name, run in runs.items():
        if name == "plain NonbondedForce":
            benchtools.thermalize(run, scene.state.temperature)
        else:
            run.step(args.warmup)
    log = benchtools.TemperatureLog(scene.state.temperature)
    times = benchtools.interleaved(runs, args.steps, args.repeats, log)
    plain = times["plain NonbondedForce"]
    print(f"default scene: {scene.n_particles} particles, {args.steps} steps x {args.repeats}, {args.threads} threads")
    for name, median in times.items():
        print(f"{name:22s} {args.steps / median:8.1f} steps/s   {median / args.steps * 1e3:6.3f} ms/step   "
              f"time / plain = {median / plain:5.2f}")
    log.check()


if __name__ == "__main__":
    benchtools.run_main(main)
