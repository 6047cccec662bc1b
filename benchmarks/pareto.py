"""Run time against error for the default scene's knobs (issue 6): a CSV and a Pareto figure.

One knob is changed at a time from the default scene (native backend, CPU platform, no buffer-force
table: the knobs' errors are differences between runs of one scene); each variant runs ``--steps``
MD steps after 2,000 of equilibration from the same start. Knobs: MD time step (collision time kept
at 0.30 ps), collision interval (at 0.01 ps), buffer width, cutoff, the native LJ force's Verlet
skin, CPU threads, and the reference backend's w refresh interval. Errors are against a
high-accuracy run of the same scene (time step 0.005 ps, collision time kept at 0.30 ps):

- ``density_error``, ``temperature_error``: largest difference of the region means (LJ slab,
  buffers, MPC region; σ/2-bin profiles averaged over each region) from the reference run's, over
  ρ0 and T0;
- ``temperature_drift``: |mean kinetic T of the box − T0| / T0;
- ``gr_error``: max |g(r) − g_ref(r)| for 0.25 ≤ r ≤ 1.0 nm, centres within 0.5 nm of the slab's
  middle (``openmm_mpc.analysis.structure``), frames every 0.5 ps;
- ``D_lj_error``, ``D_mpc_error``: relative difference of the self-diffusion coefficient from the
  reference run's, for particles that start a 2–5 ps displacement window in the middle of the LJ
  slab (|x − x_c| < 0.5 nm) or deep in the MPC region (> 1 nm from the buffers):
  D = [MSD(5 ps) − MSD(2 ps)] / (6 · 3 ps), every frame an origin.

The statistical error of each difference (from 10 blocks of the run, or 5 for g(r)) is written
beside it: a knob's error below it is not resolved.
Cost: wall seconds per simulated ns, and its ratio to the same box fully atomistic with OpenMM's
NonbondedForce at the default 0.01 ps time step, timed in the same run.

Every variant is ``openmm_mpc.Scene.default()`` with one knob changed (``scene.replace``; the cutoff
variants keep the default force cap). The kinetic temperature of every timed run (sampled 10 times
over it, checked in blocks of 5 samples) must stay within ±5% of 150 K (``benchtools``: why that
band); the fully atomistic box, which has no thermostat, has its velocities redrawn at T during its
warm-up until the lattice has melted. A run that leaves the band is named and the script exits with
status 1 before it writes the CSV or the figure.

    python benchmarks/pareto.py [--quick] [--steps 20000]   (--quick: 4,000 steps, 17 variants in about 2 minutes on 2 quiet cores)
"""

import csv
import os
import time

import mdtraj
import numpy as np
from openmm import unit

import benchtools
import openmm_mpc
from openmm_mpc import LennardJones, ProfileReporter, SlabGeometry
from openmm_mpc.analysis.reporters import PeriodicReporter
from openmm_mpc.analysis.structure import radial_distribution, slab_centers

COLLISION_TIME = 0.3  # ps, kept for every time step
VARIANTS = [("reference", {"time_step": 0.005})] + [
    ("time_step", {"time_step": value}) for value in (0.01, 0.015, 0.02, 0.03)] + [
    ("buffer_width", {"buffer_width": value}) for value in (0.7, 2.1)] + [
    ("cutoff_sigma", {"cutoff_sigma": value}) for value in (2.0, 3.0)] + [
    ("threads", {"threads": 1})] + [
    ("collision_interval", {"collision_interval": value}) for value in (20, 40)] + [
    ("neighbor_list_skin", {"neighbor_list_skin": value}) for value in (0.0, 0.1, 0.2)] + [
    ("weight_refresh_interval", {"weight_refresh_interval": value}) for value in (1, 10)]
FRAME_PS = 0.5  # ps between recorded frames (g(r) and D)


def variant_scene(options):
    scene = openmm_mpc.Scene.default()
    time_step = options.get("time_step", scene.run.time_step)
    collision = scene.collision
    interval = options.get("collision_interval", int(round(COLLISION_TIME / time_step)))
    backend = "reference" if "weight_refresh_interval" in options else "native"
    scene = scene.replace(time_step=time_step, backend=backend, collision=collision.replace(collision_interval=interval))
    if "buffer_width" in options:
        scene = scene.replace(geometry=SlabGeometry(scene.geometry.atomistic_width, options["buffer_width"]))
    for key in ("neighbor_list_skin", "weight_refresh_interval"):
        if key in options:
            scene = scene.replace(**{key: options[key]})
    if "cutoff_sigma" in options:
        lj = scene.lennard_jones
        scene = scene.replace(lennard_jones=LennardJones(lj.sigma, lj.epsilon, lj.mass, options["cutoff_sigma"] * lj.sigma,
                                                         lj.cap_distance))
    return scene


def region_means(model, reporter):
    """Density and temperature means (and standard errors) over the LJ, buffer and MPC regions."""
    scene = model.scene
    x = reporter.bin_centers
    weight = scene.geometry.switching_weight(scene.geometry.points_at(x), scene.box.lengths)
    regions = {"lj": weight == 1.0, "buffer": (weight > 0) & (weight < 1), "mpc": weight == 0.0}
    counts = np.array(reporter.counts, dtype=float)  # (samples, bins)
    kinetic = np.array(reporter.twice_kinetic)

    means = {}
    for name, mask in regions.items():
        if not mask.any():
            continue
        n = counts[:, mask].sum(1)
        density = n / (reporter.bin_volume * mask.sum())
        temperature = kinetic[:, mask].sum(1) / (3 * benchtools.BOLTZMANN * n)
        # Samples 100 steps (1 ps at 0.01 ps) apart are correlated; 10 blocks give the error.
        blocks = lambda series: np.array_split(series, 10)  # noqa: E731
        block_error = lambda series: np.std([b.mean() for b in blocks(series)], ddof=1) / np.sqrt(10)  # noqa: E731
        means[name] = (density.mean(), block_error(density), temperature.mean(), block_error(temperature))
    return means


class FrameRecorder(PeriodicReporter):
    """Unwrapped positions (nm) every ``report_interval`` steps, for g(r) and D."""

    include = ("positions",)

    def __init__(self, report_interval):
        self.report_interval, self.start_step, self.frames = int(report_interval), 0, []

    def report(self, simulation, state):
        self.frames.append(state.getPositions(asNumpy=True).value_in_unit(unit.nanometer).astype(np.float32))


def structure_and_diffusion(model, frames, frame_ps):
    """g(r) in the slab's middle and D of the LJ-slab and MPC-region particles (see the module notes)."""
    scene = model.scene
    xyz = np.array(frames)
    box = np.array(scene.box.lengths)
    trajectory = mdtraj.Trajectory(xyz, mdtraj.Topology.from_openmm(model.topology),
                                   unitcell_lengths=np.tile(box, (len(xyz), 1)), unitcell_angles=np.full((len(xyz), 3), 90.0))
    gr = radial_distribution(trajectory, 1.0, 50, centers=slab_centers(scene.geometry, 0.5), n_blocks=5)
    short, long = int(round(2.0 / frame_ps)), int(round(5.0 / frame_ps))
    distance = scene.geometry.distance_from_center(xyz[:, :, 0], box[0])  # (frames, particles)
    half = 0.5 * scene.geometry.atomistic_width
    regions = {"lj": distance < 0.5, "mpc": distance > half + scene.geometry.buffer_width + 1.0}
    diffusion = {}
    for name, inside in regions.items():
        origins = np.arange(len(xyz) - long)
        per_origin = []
        for origin in origins:
            members = inside[origin]
            if not members.any():
                continue
            msd = [np.mean(np.sum((xyz[origin + lag, members] - xyz[origin, members]) ** 2, axis=1)) for lag in (short, long)]
            per_origin.append((msd[1] - msd[0]) / (6 * (long - short) * frame_ps))
        blocks = [block.mean() for block in np.array_split(np.array(per_origin), 10)]
        diffusion[name] = (float(np.mean(per_origin)), float(np.std(blocks, ddof=1) / np.sqrt(10)))
    return gr, diffusion


def run_variant(name, options, steps, progress, log):
    scene = variant_scene(options)
    model = openmm_mpc.build_model(scene)
    simulation = model.create_simulation(properties={"Threads": str(options.get("threads", 2))})
    sample_every = int(round(1.0 / scene.run.time_step))  # one profile sample per ps
    simulated_steps = int(round(steps * 0.01 / scene.run.time_step))  # the same simulated time for every dt
    simulation.step(int(round(2000 * 0.01 / scene.run.time_step)))
    reporter = ProfileReporter(model, sample_every)
    frames = FrameRecorder(int(round(FRAME_PS / scene.run.time_step)))
    simulation.reporters += [reporter, frames]
    start = time.perf_counter()
    temperatures = benchtools.Run.of(simulation).sampled_steps(simulated_steps, 10)
    wall = time.perf_counter() - start
    for block in np.array_split(temperatures, 2):
        log.add(f"{name} {options}", block)
    simulated_ns = simulated_steps * scene.run.time_step / 1000
    progress(f"{name} {options}: {wall:.1f} s for {simulated_ns * 1000:.0f} ps")
    gr, diffusion = structure_and_diffusion(model, frames.frames, FRAME_PS)
    return scene, region_means(model, reporter), wall / simulated_ns, gr, diffusion


def atomistic_cost(steps, log):
    scene = openmm_mpc.Scene.default()
    plain = scene.replace(geometry=SlabGeometry(scene.box.lengths[0], 0.0))
    run = benchtools.Run.of(openmm_mpc.build_model(plain).create_simulation(properties={"Threads": "2"}))
    benchtools.thermalize(run, scene.state.temperature)
    start = time.perf_counter()
    temperatures = run.sampled_steps(steps, 10)
    for block in np.array_split(temperatures, 2):
        log.add("fully atomistic NonbondedForce", block)
    return (time.perf_counter() - start) / (steps * scene.run.time_step / 1000)


def pareto_front(costs, errors):
    """Indices of rows not dominated in (cost, error)."""
    order = np.lexsort((errors, costs))
    front, best = [], np.inf
    for index in order:
        if errors[index] < best:
            front.append(int(index))
            best = errors[index]
    return front


def main():
    parser = benchtools.Parser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=benchtools.positive_int, default=20000, help="MD steps at 0.01 ps (scaled for other time steps)")
    parser.add_argument("--quick", action="store_true", help="4,000 steps per variant")
    parser.add_argument("--knobs", nargs="+", choices=sorted({name for name, _ in VARIANTS} - {"reference"}),
                        help="only these knobs (the reference run is always made)")
    parser.add_argument("--replot", action="store_true", help="only redraw the figure from --csv")
    here = os.path.dirname(os.path.abspath(__file__))
    parser.add_argument("--csv", default=os.path.join(here, "results", "pareto.csv"))
    parser.add_argument("--figure", default=os.path.join(here, "..", "docs", "figures", "pareto.png"))
    args = parser.parse_args()
    if args.replot:
        replot(args.csv, args.figure)
        return
    steps = 4000 if args.quick else args.steps

    def progress(message):
        print(message, flush=True)

    log = benchtools.TemperatureLog(openmm_mpc.Scene.default().state.temperature)
    atomistic = atomistic_cost(min(steps, 5000), log)
    rows, reference = [], None
    for name, options in VARIANTS:
        if args.knobs and name != "reference" and name not in args.knobs:
            continue
        scene, means, cost, gr, diffusion = run_variant(name, options, steps, progress, log)
        if name == "reference":
            reference, reference_gr, reference_diffusion = means, gr, diffusion
        r = gr.r.value_in_unit(unit.nanometer)
        window = (r >= 0.25) & (r <= 1.0)
        gr_error = float(np.max(np.abs(gr.g - reference_gr.g)[window]))
        gr_noise = float(np.max(np.hypot(gr.error, reference_gr.error)[window]))
        diffusion_errors = {}
        for region in ("lj", "mpc"):
            value, error = diffusion[region]
            reference_value, reference_error = reference_diffusion[region]
            diffusion_errors[f"D_{region}_nm2_per_ps"] = value
            diffusion_errors[f"D_{region}_error"] = abs(value / reference_value - 1)
            diffusion_errors[f"D_{region}_error_noise"] = float(np.hypot(error, reference_error) / reference_value)
        n0, t0 = scene.state.number_density, scene.state.temperature
        shared = [region for region in means if region in reference]
        density_error = max(abs(means[r][0] - reference[r][0]) / n0 for r in shared)
        density_noise = max(np.hypot(means[r][1], reference[r][1]) / n0 for r in shared)
        temperature_error = max(abs(means[r][2] - reference[r][2]) / t0 for r in shared)
        temperature_noise = max(np.hypot(means[r][3], reference[r][3]) / t0 for r in shared)
        box_t = np.average([means[r][2] for r in means], weights=[means[r][0] for r in means])
        rows.append({"knob": name, "value": next(iter(options.values())), "time_step_ps": scene.run.time_step,
                     "wall_s_per_ns": cost, "cost_over_atomistic": cost / atomistic,
                     "density_error": density_error, "density_error_noise": density_noise,
                     "temperature_error": temperature_error, "temperature_error_noise": temperature_noise,
                     "temperature_drift": abs(box_t / t0 - 1), "gr_error": gr_error, "gr_error_noise": gr_noise,
                     **diffusion_errors,
                     **{f"T_{r}_K": means[r][2] for r in means}, **{f"rho_{r}_nm3": means[r][0] for r in means}})
    log.check()
    os.makedirs(os.path.dirname(args.csv), exist_ok=True)
    keys = sorted({key for row in rows for key in row}, key=lambda key: list(rows[0]).index(key) if key in rows[0] else 99)
    with open(args.csv, "w", newline="") as stream:
        writer = csv.DictWriter(stream, fieldnames=keys)
        writer.writeheader()
        writer.writerows(rows)
    plot(rows, args.figure, atomistic)
    for row in rows:
        print(f"{row['knob']:13s} {row['value']!s:6s} cost/atomistic {row['cost_over_atomistic']:.2f}  "
              f"density {row['density_error']:.4f} (±{row['density_error_noise']:.4f})  "
              f"T {row['temperature_error']:.4f} (±{row['temperature_error_noise']:.4f})  drift {row['temperature_drift']:.4f}  "
              f"g(r) {row['gr_error']:.3f} (±{row['gr_error_noise']:.3f})  D_lj {row['D_lj_error']:.3f} "
              f"(±{row['D_lj_error_noise']:.3f})  D_mpc {row['D_mpc_error']:.3f} (±{row['D_mpc_error_noise']:.3f})")


SHORT_NAMES = {"reference": "ref", "time_step": "dt", "buffer_width": "buffer", "cutoff_sigma": "rc/σ",
               "threads": "threads", "collision_interval": "coll. steps", "neighbor_list_skin": "skin",
               "weight_refresh_interval": "w refresh (reference backend)"}


def plot(rows, path, atomistic):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker

    costs = np.array([float(row["cost_over_atomistic"]) for row in rows])
    panels = [("density or T of a region", lambda row: max(float(row["density_error"]), float(row["temperature_error"])),
               lambda row: max(float(row["density_error_noise"]), float(row["temperature_error_noise"]))),
              ("g(r) in the slab (absolute)", lambda row: float(row["gr_error"]), lambda row: float(row["gr_error_noise"])),
              ("D, LJ slab or MPC region", lambda row: max(float(row["D_lj_error"]), float(row["D_mpc_error"])),
               lambda row: max(float(row["D_lj_error_noise"]), float(row["D_mpc_error_noise"])))]
    figure, axes = plt.subplots(1, 3, figsize=(15, 4.6))
    for axis, (title, error_of, noise_of) in zip(axes, panels):
        errors = np.array([error_of(row) for row in rows])
        for index, (row, cost, error) in enumerate(zip(rows, costs, errors)):
            axis.errorbar(cost, error, yerr=noise_of(row), fmt="o", ms=4, capsize=2, color=f"C{index % 10}")
            axis.annotate(f"{SHORT_NAMES.get(row['knob'], row['knob'])}={row['value']}", (cost, error), fontsize=6.5,
                          xytext=(3, 2), textcoords="offset points")
        front = pareto_front(costs, errors)
        axis.plot(costs[front], errors[front], "k--", lw=0.8, label="Pareto front")
        axis.set_xscale("log")
        axis.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        axis.set_xticks([0.2, 0.3, 0.5, 1, 2], ["0.2", "0.3", "0.5", "1", "2"])
        axis.set_xlabel(f"cost / fully atomistic NonbondedForce box ({atomistic:.0f} s per ns)")
        axis.set_ylabel("error vs the 0.005 ps reference run")
        axis.set_title(title, fontsize=10)
        axis.legend(fontsize=8)
    figure.tight_layout()
    figure.savefig(path, dpi=110)


def replot(csv_path, figure_path):
    """Redraw the figure from a CSV written by this script (no runs)."""
    with open(csv_path) as stream:
        rows = list(csv.DictReader(stream))
    reference = next(row for row in rows if row["knob"] == "reference")
    atomistic = float(reference["wall_s_per_ns"]) / float(reference["cost_over_atomistic"])
    plot(rows, figure_path, atomistic)


if __name__ == "__main__":
    benchtools.run_main(main)
