"""Native weighted LJ against OpenMM's NonbondedForce, and the coupled box against the all-LJ box.

    python benchmarks/native_lj.py [--box-x 14.0] [--cross 10.5] [--threads 2] [--repeats 5] [--steps 90] [--quick]

Every system comes from ``openmm_mpc.Scene.formula_matched()`` with only the box and the slab changed
(``scene.replace``): argon-like LJ at ρ* = 0.8, T = 150 K, r_c = 2.5 σ, the default force cap
(0.8 σ), MPC cells of 0.7 nm with the default collision (30 steps, 126.5°, MBS thermostat with its
buffer-cell passes), 1.4 nm buffers, dt = 0.01 ps, native backend, CPU platform. The box is
``--box-x`` × ``--cross`` × ``--cross`` nm (default 14.0 × 10.5 × 10.5: 31,417 particles; edges must
be whole numbers of 0.7 nm cells). All systems start from the package's lattice. Times are medians
of ``--repeats`` blocks of ``--steps`` steps, the blocks interleaved across the systems.

1. Pure LJ box, w ≡ 1: time per step of WeightedLJForce (per-particle w = 1; and w = 1 from a slab
   covering the box), with the scene's σ, ε, r_c, skin and cap, over the fully atomistic scene
   (the model builds a stock NonbondedForce). Target ≤ 1.5. These runs are NVE: their velocities are
   redrawn at T during the warm-up until the lattice has melted (``benchtools.thermalize``).
2. Coupled box: the slab's w > 0 region (atomistic part plus the two default 1.4 nm buffers) is a
   fraction f = 0.25, 0.5 of the box length; the model's weighted LJ + buffer force + MPC collision.
   The speedup is the time per step (= per simulated ps, same dt) of the all-LJ NonbondedForce box
   over it. Target ≥ 0.8 / f.

Before this version the coupled box had no force cap (and a hand-made setup): it heated to 10⁵ K
and beyond after about 200 steps, so the earlier speedups were taken on a diverging system. Now every
timed block must keep the kinetic temperature within ±5% of T (``benchtools``: why that band); a
system that leaves it is named and the script exits with status 1.

``--quick``: cross-section 3.5 nm (3,491 particles), 3 repeats.
"""

import numpy as np

import benchtools
import openmm_mpc
from openmm_mpc import PeriodicBox, SlabGeometry

FRACTIONS = (0.25, 0.5)


def weighted_lj(scene, **weights):
    """The native WeightedLJForce with the scene's LJ parameters (not reachable from a scene when w ≡ 1)."""
    from openmm_mpc.backends import native  # the native backend's force factory: the only non-top-level import here

    return native.weighted_lj_force(scene.lennard_jones, scene.execution.neighbor_list_skin, **weights)


def main():
    parser = benchtools.Parser(description=__doc__.splitlines()[0])
    parser.add_argument("--box-x", type=benchtools.positive_float, default=14.0, help="box length along x, nm")
    parser.add_argument("--cross", type=benchtools.positive_float, default=10.5, help="box y and z edges, nm")
    parser.add_argument("--threads", type=benchtools.positive_int, default=2)
    parser.add_argument("--repeats", type=benchtools.positive_int, default=5)
    parser.add_argument("--steps", type=benchtools.positive_int, default=90, help="MD steps per timed block")
    parser.add_argument("--warmup", type=benchtools.positive_int, default=600,
                        help="untimed steps of the coupled boxes first")
    parser.add_argument("--quick", action="store_true", help="cross-section 3.5 nm, 3 repeats")
    args = parser.parse_args()
    if args.quick:
        args.cross, args.repeats = 3.5, 3
    default = openmm_mpc.Scene.formula_matched()
    length = args.box_x
    buffer_width = default.geometry.buffer_width
    scene = plain = default.replace(box=PeriodicBox(length, args.cross, args.cross), backend="native",
                                    geometry=SlabGeometry(length, 0.0))
    coupled = {}
    for fraction in FRACTIONS:
        if fraction * length < 2 * buffer_width:
            raise ValueError(f"--box-x: f = {fraction} of {length} nm is narrower than the two {buffer_width} nm buffers")
        coupled[fraction] = scene.replace(geometry=SlabGeometry(fraction * length - 2 * buffer_width, buffer_width))

    properties = {"Threads": str(args.threads)}
    plain_model = openmm_mpc.build_model(plain)
    runs = {"NonbondedForce": benchtools.Run.of(plain_model.create_simulation(properties=properties))}
    n = plain.n_particles
    for name, weights in (("weighted w=1", {"weights": np.ones(n)}),
                          ("weighted slab w=1", {"geometry": SlabGeometry(2 * length, 0.0, center=0.5 * length)})):
        system = benchtools.system_with(plain_model, [weighted_lj(scene, **weights)])
        runs[name] = benchtools.Run.of(benchtools.context_for(plain_model, system, args.threads))
    for run in runs.values():
        benchtools.thermalize(run, scene.state.temperature)
    active = {}
    for fraction, coupled_scene in coupled.items():
        model = openmm_mpc.build_model(coupled_scene)
        positions = model.positions.value_in_unit(model.positions.unit)
        active[fraction] = float(np.mean(coupled_scene.geometry.switching_weight(positions, coupled_scene.box.lengths) > 0))
        runs[f"coupled f={fraction}"] = run = benchtools.Run.of(model.create_simulation(properties=properties))
        run.step(args.warmup)
    print(f"N = {n}, box {length} x {args.cross} x {args.cross} nm, CPU platform, {args.threads} threads, "
          f"median of {args.repeats} x {args.steps} steps, interleaved")
    log = benchtools.TemperatureLog(scene.state.temperature)
    t = {name: seconds / args.steps for name, seconds in
         benchtools.interleaved(runs, args.steps, args.repeats, log).items()}
    t_nb = t["NonbondedForce"]
    print(f"pure LJ: NonbondedForce {1e3 * t_nb:.2f} ms/step; WeightedLJForce w=1 per particle "
          f"{1e3 * t['weighted w=1']:.2f} ms/step (ratio {t['weighted w=1'] / t_nb:.2f}), w=1 from slab geometry "
          f"{1e3 * t['weighted slab w=1']:.2f} ms/step (ratio {t['weighted slab w=1'] / t_nb:.2f}); target <= 1.5")
    for fraction in FRACTIONS:
        t_c = t[f"coupled f={fraction}"]
        print(f"coupled f = {fraction} (slab {coupled[fraction].geometry.atomistic_width:.2f} nm + 2 x {buffer_width} nm; "
              f"fraction with w > 0 at the start: {active[fraction]:.3f}): {1e3 * t_c:.2f} ms/step, "
              f"speedup over all-LJ NonbondedForce {t_nb / t_c:.2f}; target >= {0.8 / fraction:.1f}")
    log.check()


if __name__ == "__main__":
    benchtools.run_main(main)
