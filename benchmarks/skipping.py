"""What a scene does not need, it does not pay for: pure-LJ and pure-MPC scenes against their baselines.

Both scenes are ``openmm_mpc.Scene.formula_matched()`` with a cubic box of edge ``--box`` and only the
slab (and, for pure MPC, the identity) changed with ``scene.replace``.

- **Pure LJ** (the slab covers the box, w ≡ 1): the scene's Simulation (``build_model(...).
  create_simulation()``) against a System written by hand with OpenMM's NonbondedForce (same
  particles, cutoff, no dispersion correction, same start), interleaved; target time ratio ≤ 1.05.
  Both are NVE: their velocities are redrawn at T during the warm-up until the lattice has melted
  (``benchtools.thermalize``).
- **Pure MPC** (w ≡ 0): particle-collisions per second streamed one MD step per collision
  (``openmm_mpc.model.collision_step_scene``) against the same scene with 30 MD steps per
  collision, interleaved.

Every timed block must keep the kinetic temperature within ±5% of 150 K (``benchtools``: why that
band); a system that leaves it is named and the script exits with status 1.

    python benchmarks/skipping.py [--repeats 5] [--threads 2] [--box 7.0] [--quick]

``--quick``: 3 repeats, 200 LJ steps and 30 collisions per block (else 500 and 100).
"""

import openmm
from openmm import app, unit

import benchtools
import openmm_mpc
from openmm_mpc import ConstantIdentity, PeriodicBox, SlabGeometry


def collision_step_scene(scene):
    from openmm_mpc.model import collision_step_scene as one_step_per_collision  # not in the top-level API

    return one_step_per_collision(scene)


def main():
    parser = benchtools.Parser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=benchtools.positive_int, default=5)
    parser.add_argument("--threads", type=benchtools.positive_int, default=2)
    parser.add_argument("--box", type=benchtools.positive_float, default=7.0, help="cubic box edge, nm (multiple of 0.7)")
    parser.add_argument("--quick", action="store_true", help="3 repeats, shorter blocks")
    args = parser.parse_args()
    lj_steps, collisions = (200, 30) if args.quick else (500, 100)
    if args.quick:
        args.repeats = 3
    base = openmm_mpc.Scene.formula_matched().replace(box=PeriodicBox(args.box, args.box, args.box),
                                              geometry=SlabGeometry(args.box, 0.0))
    properties = {"Threads": str(args.threads)}
    temperature = base.state.temperature

    lj_model = openmm_mpc.build_model(base)
    forces = [force.getName() for force in lj_model.system.getForces()]
    hand_written = app.Simulation(lj_model.topology, benchtools.system_with(lj_model, [benchtools.plain_nonbonded(base)]),
                                  openmm.VerletIntegrator(base.run.time_step * unit.picosecond),
                                  openmm.Platform.getPlatformByName("CPU"), properties)
    hand_written.context.setPositions(lj_model.positions)
    hand_written.context.setVelocities(lj_model.velocities)
    lj = {"scene": benchtools.Run.of(lj_model.create_simulation(properties=properties)),
          "hand-written": benchtools.Run.of(hand_written)}
    for run in lj.values():
        benchtools.thermalize(run, temperature)
    log = benchtools.TemperatureLog(temperature)
    lj_times = benchtools.interleaved(lj, lj_steps, args.repeats, log)
    print(f"pure LJ, {base.n_particles} particles, forces {forces}, {args.threads} threads, median of {args.repeats} x "
          f"{lj_steps} steps")
    for name, seconds in lj_times.items():
        print(f"  {name:13s} {lj_steps / seconds:8.1f} steps/s")
    print(f"  time ratio scene / hand-written = {lj_times['scene'] / lj_times['hand-written']:.3f}  (target <= 1.05)")

    interval = base.collision.collision_interval
    mpc_scene = base.replace(identity=ConstantIdentity(0.0), geometry=SlabGeometry(0.0, 0.0), steps=collisions * interval)
    mpc = {"MD steps": benchtools.Run.of(openmm_mpc.build_model(mpc_scene).create_simulation(properties=properties)),
           "one step per collision": benchtools.Run.of(
               openmm_mpc.build_model(collision_step_scene(mpc_scene)).create_simulation(properties=properties))}
    steps = {"MD steps": collisions * interval, "one step per collision": collisions}
    for name, run in mpc.items():
        run.step(steps[name] // 5 or 1)  # warm up
    mpc_times = benchtools.interleaved(mpc, steps, args.repeats, log)
    n = mpc_scene.n_particles
    print(f"pure MPC, {n} particles, {interval} MD steps per collision, median of {args.repeats} x {collisions} collisions")
    for name, seconds in mpc_times.items():
        print(f"  {name:22s} {collisions / seconds:8.1f} collisions/s  {n * collisions / seconds:.3g} particle-collisions/s")
    print(f"  speedup = {mpc_times['MD steps'] / mpc_times['one step per collision']:.2f}x")
    log.check()


if __name__ == "__main__":
    benchtools.run_main(main)
