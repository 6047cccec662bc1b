"""The MPC collision alone: native (C++) against the NumPy reference, N ≈ 31,000 and 127,000.

    python benchmarks/native_collision.py [--repeats 7] [--quick]

The scenes are ``openmm_mpc.Scene.formula_matched()`` with only the box and the slab changed
(``scene.replace``): default density (ρ* = 0.8, 6.98 particles per 0.7 nm cell), the default collision
(126.5°, MBS thermostat at 150 K with buffer cells), a slab whose w > 0 region (atomistic part plus
the default 1.4 nm buffers) is a quarter of the box (P = 1 − w(x_cm); 3/4 of the box is MPC); boxes
14.0 × 10.5 × 10.5 nm (31,417 particles) and 28.0 × 16.8 × 13.3 nm (127,340). Positions and velocities
are the package's start state (lattice, Maxwell–Boltzmann at T); the collision force is the
native model's (``build_model(scene).collision_force``).

Times are medians; the ratio is NumPy time / native time measured in the same run. "native" times
call the C++ collision on NumPy arrays in place (``MPCCollisionForce.collideInPlace``, what
``openmm_mpc.backends.native.collide`` wraps after validating its arguments), the calls of both interleaved.
"in Context" is the extra time per MD step of a Context whose only force is the scene's collision
force set to collide every step (no passes between collisions), over one with no force (CPU platform),
including the copies of positions and velocities out of and into the Context; blocks interleaved,
each timed block's kinetic T checked to stay within ±5% of 150 K (``benchtools``: why that band; a
failure names the system and exits with status 1).

``--quick``: only the smaller box, 3 repeats.
"""

import os

import benchtools
import openmm_mpc
from openmm_mpc import PeriodicBox, SlabGeometry

BOXES = ((14.0, 10.5, 10.5), (28.0, 16.8, 13.3))
SEED = 2024


def scene_for(lengths):
    default = openmm_mpc.Scene.formula_matched()
    buffer_width = default.geometry.buffer_width
    return default.replace(box=PeriodicBox(*lengths), backend="native",
                           geometry=SlabGeometry(0.25 * lengths[0] - 2 * buffer_width, buffer_width))


def in_context_overhead(scene, threads, log, steps=20, repeats=5):
    """Seconds per step added by the scene's collision force colliding every step, CPU platform."""
    collision = scene.collision
    every_step = collision.replace(collision_interval=1,
                                   thermostat=collision.thermostat.replace(passes_between_collisions=0))
    model = openmm_mpc.build_model(scene.replace(collision=every_step))
    runs = {}
    for name, forces in ((f"N={scene.n_particles} no force", []),
                         (f"N={scene.n_particles} collision every step", [model.collision_force])):
        system = benchtools.system_with(model, forces, clone=True)
        runs[name] = benchtools.Run.of(benchtools.context_for(model, system, threads))
    without, with_force = benchtools.interleaved(runs, steps, repeats, log, warmup=2).values()
    return (with_force - without) / steps


def main():
    parser = benchtools.Parser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=benchtools.positive_int, default=7)
    parser.add_argument("--quick", action="store_true", help="only the smaller box, 3 repeats")
    args = parser.parse_args()
    from openmm_mpc.backends import native  # the native backend's array interface (not in the top-level API)
    from openmm_mpc.backends.reference.collision import collide  # the NumPy reference (not in the top-level API)

    boxes = BOXES[:1] if args.quick else BOXES
    if args.quick:
        args.repeats = 3
    print(f"cores available: {os.cpu_count()}; median of {args.repeats}")
    print(f"{'N':>8} {'numpy ms':>9} {'native 1T ms':>12} {'native 2T ms':>12} {'ratio 1T':>8} {'ratio 2T':>8} "
          f"{'in Context 2T ms':>16} {'collisions/s/core (1T)':>22}")
    log = None
    for lengths in boxes:
        scene = scene_for(lengths)
        log = log or benchtools.TemperatureLog(scene.state.temperature)
        model = openmm_mpc.build_model(scene)
        positions, velocities = (quantity.value_in_unit(quantity.unit) for quantity in (model.positions, model.velocities))
        masses, box, rule, force = model.masses, scene.box.lengths, scene.collision, model.collision_force
        n = len(masses)
        _, stats = native.collide(force, positions, velocities, masses, box, 5)
        work = velocities.copy()
        t_numpy, t1, t2 = benchtools.interleaved_calls([
            lambda: collide(positions, velocities, masses, box, rule, SEED, 5, geometry=scene.geometry, kT=scene.kT),
            lambda: force.collideInPlace(positions, work, masses, None, *box, 5, 1, False),
            lambda: force.collideInPlace(positions, work, masses, None, *box, 5, 2, False)], args.repeats)
        t_context = in_context_overhead(scene, 2, log)
        rate = stats["collided_particles"] / t1
        print(f"{n:>8} {1e3 * t_numpy:>9.2f} {1e3 * t1:>12.2f} {1e3 * t2:>12.2f} "
              f"{t_numpy / t1:>8.1f} {t_numpy / t2:>8.1f} {1e3 * t_context:>16.2f} {rate:>22.3e}")
        print(f"{'':>8} ({stats['collided_particles']} of {n} particles in {stats['collided_cells']} colliding cells)")
    log.check()


if __name__ == "__main__":
    benchtools.run_main(main)
