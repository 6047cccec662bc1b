"""A solvated polymer in the coupled box against the same polymer fully atomistic (issue 15, item 5).

The polymer of examples/polymer_in_sphere.py (10 Kremer–Grest beads: FENE bonds, WCA between
beads, argon-like σ, ε, m) in the default solvent (argon at ρ* = 0.8, 150 K) in a 7.0 nm box
(6,981 particles before the overlap is removed), two ways:

- ``coupled``: the example's atomistic sphere (R = 2.3 nm; 2.0 nm before the fourteenth session,
  ``--shell-scene validation/scenes/polymer_sphere_tight.toml``) and 0.7 nm shell following the polymer's
  centre of mass every 10 steps, the MPC fluid beyond (native backend, CPU platform);
- ``atomistic``: the whole box atomistic (the plugin's LJ at w = 1 everywhere, VerletIntegrator: the
  forces of a NonbondedForce with the same cutoff, the energy shifted at r_c), NVE after the
  velocities are rescaled to T every 100 steps during the start.

Both start from the same placement and run ``--ps`` ps after ``--equilibration-ps``, once per seed of
``--seeds`` (independent velocities and collisions). Every 0.1 ps the polymer's radius of gyration,
end-to-end distance and centre of mass are recorded; every 1 ps the polymer–solvent pair distances
are histogrammed (g(r) normalised by the solvent's mean number density), and so are the solvent's
distances from the region's centre (coupled; the atomistic box: the polymer's centre of mass, which
the region follows) in 50 shells of equal volume out to half the box: the density in the region's
frame, over the solvent's mean. D of the centre of mass is
the slope of its MSD between 10 and 100 ps (``--fit``), plus the Yeh–Hummer term with the seed's
η = 1.74e-4 Pa s (both boxes' fluids are matched to it). Each run's errors: standard error over 5
blocks. The runs of a kind pool (``combined`` in the JSON) into the mean D with two errors: the
spread of the runs' D (independent runs: the one to quote) and the spread of all their blocks (400 ps
blocks fitted up to 100 ps are short, so their D scatter widely; adjacent ones share slow motion).
Every run also records how far the polymer's farthest bead got from the region's centre (it must
stay in the atomistic core), the mean kinetic temperature, its MSD and its wall time. ``--reuse``
keeps the runs already in ``--out`` (the file is rewritten after every run, so a stopped series
keeps what it finished); ``--redraw`` only pools and draws.

    python validation/solute_structure.py   (seed 7, both boxes: about 20 minutes on 1 thread)
    python validation/solute_structure.py --kinds atomistic --seeds 11 12 --reuse
"""

import os
import sys
import time

import numpy as np
import openmm
from openmm import unit

import openmm_mpc
from openmm_mpc._units import PASCAL_SECOND_PER_MD_VISCOSITY, kinetic_temperature
from openmm_mpc.buffer.motion_correction import MOTION_CORRECTION_SHAPES
from openmm_mpc.physics.geometry import minimum_image
from openmm_mpc.run.progress import StepProgress
from openmm_mpc.transport.estimators import yeh_hummer_correction
from openmm_mpc.transport.matching import SEED_VISCOSITY_PA_S

from _common import parser_for, prepare_outputs
from _solute_pooling import combined, earlier_runs, refitted, table_digest, variant, write

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "examples"))
from polymer_in_sphere import EPSILON, SIGMA, bead_spring_polymer, polymer_scene, with_sphere_of  # noqa: E402

BLOCKS = 5
G_R_MAX, G_BINS = 1.5, 75  # nm, bins of 0.02 nm
PROFILE_SHELLS = 50  # shells of equal volume out to half the box about the region's centre


def build(kind, seed, follow_interval=10, streaming=True, remove_net_force=False, shell_scene=None,
          motion_correction_time=0.0, tether=0.0, motion_correction_shape="table"):
    """The model of ``kind``; ``streaming`` False: the coupled box with VerletIntegrator and a CMMotionRemover;
    ``remove_net_force``: the following region's buffer force without a net push
    (``FollowAtoms(remove_buffer_net_force=True)``); ``shell_scene``: a scene TOML whose sphere and
    buffer-force table the coupled box takes instead of the example's (same box and fluid);
    ``motion_correction_time`` (ps, with ``remove_net_force``): the buffer force's motion correction
    (``FollowAtoms(motion_correction_time=...)``) and its field's shape (``motion_correction_shape``);
    ``tether`` (kJ/mol/nm², coupled box with the region fixed): a harmonic pull of the polymer's centre of mass to the region's centre, which keeps the
    polymer in the core without moving the region and leaves its shape's distribution alone."""
    system, topology, positions = bead_spring_polymer()
    scene = polymer_scene(1).replace(seed=seed, backend="native", platform="CPU", mpc_streaming=streaming)
    if kind == "coupled" and shell_scene is not None:
        try:
            scene = with_sphere_of(scene, shell_scene)
        except ValueError as error:
            raise SystemExit(f"--shell-scene: {error}")
    if tether:
        pull = openmm.CustomCentroidBondForce(1, "0.5*k_tether*((x1-x0)^2 + (y1-y0)^2 + (z1-z0)^2)")
        for name, value in zip(("k_tether", "x0", "y0", "z0"), (tether, *scene.geometry.center)):
            pull.addGlobalParameter(name, float(value))
        pull.addGroup(list(range(system.getNumParticles())))  # mass-weighted: the centre of mass
        pull.addBond([0], [])
        system.addForce(pull)
    if kind == "coupled":
        if remove_net_force and follow_interval:  # the solute's particles come first in the model
            scene = scene.replace(region_change=openmm_mpc.FollowAtoms(
                range(system.getNumParticles()), follow_interval, remove_buffer_net_force=True,
                motion_correction_time=motion_correction_time, motion_correction_shape=motion_correction_shape))
            follow_interval = 0  # solvate keeps the scene's region_change
        return openmm_mpc.solvate(system, topology, positions, scene=scene, sigma=SIGMA, epsilon=EPSILON,
                                  follow_interval=follow_interval)
    box = scene.box.lengths[0]
    scene = scene.replace(buffer_force_table=None, buffer_core_reach=0.0)  # the whole box atomistic: no buffer
    return openmm_mpc.solvate(system, topology, positions, scene=scene, sigma=SIGMA, epsilon=EPSILON,
                              geometry=openmm_mpc.SlabGeometry(box, 0.0), follow_interval=0)


def blocked(values):
    """Mean and standard error over BLOCKS consecutive blocks of a series."""
    blocks = np.array_split(np.asarray(values, dtype=float), BLOCKS)
    means = np.array([block.mean() for block in blocks])
    return float(np.mean(values)), float(means.std(ddof=1) / np.sqrt(BLOCKS))


def com_msd(times, centers, fit=(10.0, 100.0)):
    """The centre of mass's MSD (nm²), averaged over time origins, at lags every 5 ps across ``fit`` (ps)."""
    dt = times[1] - times[0]
    lags = np.arange(int(round(fit[0] / dt)), int(round(fit[1] / dt)) + 1, max(1, int(round(5.0 / dt))))
    msd = np.array([np.mean(np.sum((centers[lag:] - centers[:-lag]) ** 2, axis=1)) for lag in lags])
    return lags * dt, msd


def com_diffusion(times, centers, fit=(10.0, 100.0)):
    """D from the slope of the centre of mass's MSD between ``fit`` (ps), averaged over time origins."""
    lags_ps, msd = com_msd(times, centers, fit)
    return float(np.polyfit(lags_ps, msd, 1)[0] / 6.0)


def start_run(simulation, kind, scene, masses, steps):
    """``steps`` MD steps of start; the atomistic box (no thermostat) is brought to T every 100 steps, then NVE."""
    for _ in range(steps // 100):
        simulation.step(100)
        if kind == "atomistic":
            state = simulation.context.getState(getVelocities=True)
            velocities = state.getVelocities(asNumpy=True).value_in_unit(unit.nanometer / unit.picosecond)
            ratio = scene.state.temperature / kinetic_temperature(velocities, masses)
            simulation.context.setVelocities(velocities * np.sqrt(ratio))


def run(kind, seed, ps, equilibration_ps, follow_interval=10, streaming=True, fit=(10.0, 100.0), remove_net_force=False,
        shell_scene=None, motion_correction_time=0.0, tether=0.0, motion_correction_shape="table"):
    started = time.perf_counter()
    model = build(kind, seed, follow_interval, streaming, remove_net_force, shell_scene, motion_correction_time, tether,
                  motion_correction_shape)
    corrected = bool(remove_net_force and kind == "coupled" and follow_interval)
    simulation = model.create_simulation()
    scene = model.scene
    dt = scene.run.time_step
    box = np.asarray(scene.box.lengths)
    polymer = model.solute_indices
    solvent = np.setdiff1d(np.arange(model.n_particles), polymer)
    masses = model.masses
    steps, start = int(round(ps / dt)), int(round(equilibration_ps / dt))
    simulation.reporters.append(StepProgress(start + steps, f"solute_structure {kind} seed {seed}"))
    start_run(simulation, kind, scene, masses, start)
    gyration, end_to_end, centers, temperatures, farthest = [], [], [], [], 0.0
    pair_counts = np.zeros(G_BINS)
    edges = np.linspace(0.0, G_R_MAX, G_BINS + 1)
    profile_edges = 0.5 * box[0] * np.cbrt(np.linspace(0.0, 1.0, PROFILE_SHELLS + 1))
    profile_counts = np.zeros(PROFILE_SHELLS)
    for index in range(steps // 10):
        simulation.step(10)
        full = index % 10 == 9
        state = simulation.context.getState(getPositions=True, getVelocities=full)
        positions = state.getPositions(asNumpy=True).value_in_unit(unit.nanometer)
        beads = positions[polymer]
        gyration.append(np.sqrt(np.mean(np.sum((beads - beads.mean(0)) ** 2, axis=1))))
        end_to_end.append(np.linalg.norm(beads[-1] - beads[0]))
        centers.append(masses[polymer] @ beads / masses[polymer].sum())  # unwrapped: the polymer is whole
        if kind == "coupled":
            farthest = max(farthest, float(model.scene.geometry.distance(beads, box).max()))  # the region moves
        if full:
            delta = minimum_image(positions[solvent][None, :, :] - beads[:, None, :], box)
            pair_counts += np.histogram(np.linalg.norm(delta, axis=2), bins=edges)[0]
            # The solvent about the region's centre (coupled; it moves) or the polymer's centre of mass
            # (atomistic, the centre the region follows), for the density in the region's frame.
            middle = model.scene.geometry.center if kind == "coupled" else centers[-1]
            distances = np.linalg.norm(minimum_image(positions[solvent] - np.asarray(middle), box), axis=1)
            profile_counts += np.histogram(distances, bins=profile_edges)[0]
            velocities = state.getVelocities(asNumpy=True).value_in_unit(unit.nanometer / unit.picosecond)
            temperatures.append(kinetic_temperature(velocities, masses))
    times = np.arange(1, len(centers) + 1) * 10 * dt
    centers = np.array(centers)
    shells = 4.0 / 3.0 * np.pi * (edges[1:] ** 3 - edges[:-1] ** 3)
    density = len(solvent) / np.prod(box)
    g = pair_counts / (len(temperatures) * len(polymer) * density * shells)
    d_pbc = com_diffusion(times, centers, fit)
    lags_ps, msd = com_msd(times, centers, fit)
    d_blocks = [com_diffusion(block_times, block, fit) for block_times, block in  # none where a block is short
                zip(np.array_split(times, BLOCKS), np.array_split(centers, BLOCKS))] if ps >= 2 * BLOCKS * fit[1] else []
    correction = yeh_hummer_correction(scene.state.temperature, SEED_VISCOSITY_PA_S / PASCAL_SECOND_PER_MD_VISCOSITY,
                                       box[0])
    rg, rg_error = blocked(gyration)
    re2, re2_error = blocked(np.square(end_to_end))
    histogram = np.histogram(end_to_end, bins=np.linspace(0.0, 3.0, 31), density=True)[0]
    return {"kind": kind, "seed": seed, "follow_interval": follow_interval if kind == "coupled" else None,
            "buffer_net_force_removed": corrected,
            "buffer_motion_correction_ps": motion_correction_time if corrected else 0.0,
            "buffer_motion_correction_shape": motion_correction_shape if corrected and motion_correction_time else "table",
            "com_tether_kJ_per_mol_nm2": tether,
            "integrator": type(simulation.integrator).__name__,
            "sampled_ps": ps, "n_particles": model.n_particles,
            "mean_temperature_K": float(np.mean(temperatures)),
            "radius_of_gyration_nm": rg, "radius_of_gyration_error": rg_error,
            "mean_square_end_to_end_nm2": re2, "mean_square_end_to_end_error": re2_error,
            "end_to_end_histogram_per_nm": histogram.tolist(), "end_to_end_bin_edges_nm": np.linspace(0, 3, 31).tolist(),
            "com_D_pbc_nm2_per_ps": d_pbc, "com_D_error": float(np.std(d_blocks, ddof=1) / np.sqrt(BLOCKS)) if d_blocks else None,
            "com_D_fit_ps": list(fit),
            "com_D_blocks_nm2_per_ps": (np.array(d_blocks) + correction).tolist(),
            "com_msd_lags_ps": lags_ps.tolist(), "com_msd_nm2": msd.tolist(), "wall_s": time.perf_counter() - started,
            "yeh_hummer_correction_nm2_per_ps": correction, "com_D_corrected_nm2_per_ps": d_pbc + correction,
            "g_r_nm": (0.5 * (edges[1:] + edges[:-1])).tolist(), "g": g.tolist(),
            "profile_edges_nm": profile_edges.tolist(),  # solvent density over its mean, equal-volume shells
            "solvent_density_profile": (profile_counts / (len(temperatures) * density * np.diff(
                4.0 / 3.0 * np.pi * profile_edges ** 3))).tolist(),
            "farthest_bead_from_region_center_nm": farthest if kind == "coupled" else None,
            "atomistic_radius_nm": scene.geometry.atomistic_radius if kind == "coupled" else None,
            "buffer_width_nm": scene.geometry.buffer_width if kind == "coupled" else None,
            "buffer_core_reach_nm": scene.buffer_core_reach if kind == "coupled" else 0.0,
            "buffer_force_table": os.path.basename(scene.buffer_force_table or "") or None,
            "buffer_force_table_sha256": table_digest(scene.buffer_force_table)
            if kind == "coupled" and scene.buffer_force_table else None,
            "thermostat_passes_between_collisions": scene.collision.thermostat.passes_between_collisions
            if kind == "coupled" and scene.collision.thermostat is not None else None}


def main():
    parser = parser_for(__doc__)
    parser.add_argument("--ps", type=float, default=2000.0, help="sampled time of each run, ps (default 2000)")
    parser.add_argument("--equilibration-ps", type=float, default=50.0)
    parser.add_argument("--seeds", type=int, nargs="+", default=[7],
                        help="one independent run of each kind per seed (default 7)")
    parser.add_argument("--follow-interval", type=int, default=10,
                        help="coupled box: MD steps between moves of the region onto the polymer; 0: it stays (default 10)")
    parser.add_argument("--verlet", action="store_true",
                        help="coupled box: VerletIntegrator and a CMMotionRemover instead of the streaming integrator")
    parser.add_argument("--remove-buffer-net-force", action="store_true",
                        help="coupled box, region following: the buffer force without a net push "
                             "(FollowAtoms(remove_buffer_net_force=True); its runs pool apart)")
    parser.add_argument("--motion-correction-time", type=float, default=0.0, metavar="PS",
                        help="coupled box, with --remove-buffer-net-force: the buffer force's motion correction "
                             "(FollowAtoms(motion_correction_time=PS); default 0: none); its runs pool apart")
    parser.add_argument("--motion-correction-shape", choices=MOTION_CORRECTION_SHAPES, default="table",
                        help="with --motion-correction-time: its field's shape (default table); its runs pool apart")
    parser.add_argument("--shell-scene", default=None, metavar="TOML",
                        help="coupled box: the sphere and buffer-force table of this scene (same box and fluid as "
                             "the example's; e.g. validation/scenes/polymer_sphere_wide.toml); its runs pool apart")
    parser.add_argument("--tether", type=float, default=0.0, metavar="K",
                        help="coupled box, with --follow-interval 0: the polymer's centre of mass pulled to the "
                             "region's centre by a spring of K kJ/mol/nm2 (default 0: none); its runs pool apart")
    parser.add_argument("--fit", type=float, nargs=2, default=[10.0, 100.0], metavar=("FROM", "TO"),
                        help="lags (ps) over which the centre of mass's MSD is fitted (default 10 100); blocks "
                             "of the run give an error only where they are at least twice TO long")
    parser.add_argument("--kinds", nargs="+", default=["coupled", "atomistic"], choices=["coupled", "atomistic"])
    parser.add_argument("--reuse", action="store_true",
                        help="keep the runs already in the --out file and add these to them (a run of the same "
                             "kind, seed and following replaces its earlier one); the file is written after every run")
    parser.add_argument("--redraw", action="store_true",
                        help="no runs: the combined numbers and the figure from the existing --out file")
    parser.add_argument("--refit", type=float, nargs=2, metavar=("FROM", "TO"),
                        help="with --redraw: also each variant's D_com refitted over these lags (ps) from the stored MSDs")
    parser.add_argument("--out", default=os.path.join(HERE, "results", "solute_structure.json"))
    parser.add_argument("--figure", default=os.path.join(HERE, "..", "docs", "figures", "solute_structure.png"),
                        help="the figure's path; none: no figure")
    args = parser.parse_args()
    args.figure = None if args.figure == "none" else args.figure
    if args.motion_correction_time < 0 or (args.motion_correction_time and not args.remove_buffer_net_force):
        parser.error("--motion-correction-time: a time >= 0 ps, and only with --remove-buffer-net-force")
    if args.motion_correction_shape != "table" and not args.motion_correction_time:
        parser.error("--motion-correction-shape: only with --motion-correction-time")
    if args.tether < 0 or (args.tether and (args.follow_interval or args.kinds != ["coupled"])):
        parser.error("--tether: a spring constant >= 0 kJ/mol/nm2, and only with --kinds coupled --follow-interval 0")
    prepare_outputs(args, None if args.redraw or args.reuse else args.out, args.figure)  # --reuse extends it
    runs = earlier_runs(args.out) if args.reuse or args.redraw else []
    if args.redraw:
        write(runs, args.out)  # the combined numbers as this version computes them
        for name, numbers in refitted(runs, args.refit).items() if args.refit else ():
            print(f"{name}: D_com over {args.refit[0]:g}-{args.refit[1]:g} ps lags, {numbers['runs']} runs: "
                  f"{numbers['com_D_corrected_nm2_per_ps']:.5f} +- {numbers['com_D_error_over_runs']} nm2/ps")
    for seed in [] if args.redraw else args.seeds:
        for kind in args.kinds:
            result = run(kind, seed, args.ps, args.equilibration_ps, args.follow_interval, not args.verlet,
                         tuple(args.fit), args.remove_buffer_net_force, args.shell_scene, args.motion_correction_time,
                         args.tether, args.motion_correction_shape)
            runs = [earlier for earlier in runs if (variant(earlier), earlier["seed"]) != (variant(result), seed)]
            runs.append(result)
            report(result)
            write(runs, args.out)
    for name, pooled in combined(runs).items():
        print(f"{name}: {pooled['runs']} runs, {pooled['sampled_ps']:.0f} ps: D_com "
              f"{pooled['com_D_corrected_nm2_per_ps']:.5f} +- {pooled['com_D_error_over_runs']} (over runs) "
              f"+- {pooled['com_D_error_over_blocks']} (over {pooled['blocks']} blocks) nm2/ps", flush=True)
    if args.figure:
        from _solute_figure import plot

        plot(runs, args.figure)


def report(result):
    print(f"{result['kind']} seed {result['seed']}: T {result['mean_temperature_K']:.2f} K, "
          f"R_g {result['radius_of_gyration_nm']:.4f} +- {result['radius_of_gyration_error']:.4f} nm, "
          f"<R_e^2> {result['mean_square_end_to_end_nm2']:.4f} +- {result['mean_square_end_to_end_error']:.4f} nm2, "
          f"D_com {result['com_D_corrected_nm2_per_ps']:.5f} +- {result['com_D_error']} nm2/ps, "
          f"farthest bead {result['farthest_bead_from_region_center_nm']}, wall {result.get('wall_s', 0):.0f} s",
          flush=True)


if __name__ == "__main__":
    main()
