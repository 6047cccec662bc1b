"""Validation (issue 14, item 6): a cosine shear flow driven across the LJ slab of the coupled default scene.

The default scene with its shipped buffer-force table and a cosine body force
(:class:`openmm_mpc.BodyForce`, A cos(2π x / L_x) along y, a velocity kick at every collision,
0.3 ps). With the slab in the middle of the box (x = L_x/2, the trough of the cosine) the buffers sit
where the shear rate is largest (|sin kx| = 0.55–0.98 across them), so a viscosity that changes at
the interface shows there.

Measured, every kick (just before it), after a transient of about 6 decay times 1/(ν k²):

- the amplitude U = 2 ⟨v_y cos kx⟩ over all particles, with the error of 10 blocks;
- the profile of ⟨v_y⟩ in bins along x (σ/2 wide), with block errors, and its departure from the
  best cosine (χ² over the bins, largest deviation in the buffer bins);
- the kinetic temperature from v_x and v_z (the flow is along y), for the viscous heating.

Compared with (all from stored measurements, none typed in here):

- the homogeneous fluid of the target η = 1.74e-4 Pa s, U = A ρ L²/(4π² η) times the before-kick
  factor x/(eˣ − 1), x = ν k² τ (:func:`~openmm_mpc.transport.campaigns.shear.forced_amplitude`);
- the MPC fluid alone (η by periodic forcing, ``--mpc-viscosity``: the default scene's match,
  mpc_match_default_rho0.79_T154.json) and the LJ fluid alone (Green–Kubo, ``--lj-transport``:
  lj_transport_rho0.79_T154.json), each as a homogeneous fluid;
- the composite fluid of those two η joined through the buffer (η(x) = w η_LJ + (1 − w) η_MPC),
  solved for its steady profile (:func:`~openmm_mpc.transport.campaigns.shear.steady_shear_profile`):
  what the measured η mismatch would look like, the same with η_LJ at ±1 of its error bars, and a
  hypothetical η_LJ = η_MPC / 2 for a mismatch large enough to see;
- fitted: the η of the slab and of the MPC fluid that the measured profile implies, the composite
  least-squares fitted to it (:func:`fit_viscosities`);
- with ``--buffer-viscosity``: the composite with the measured η(w) of constant-w fluids in the
  buffers (random_walk_viscosity.py runs), no parameter fitted; ``chi2_of_profile_against`` gives
  the measured bins' χ² against it, the homogeneous target and the w-weighted composite.

    python validation/interface_shear.py [--sample-ps 6000] [--flow-fraction 0.2]   (about 20 min, 1 thread)
    python validation/interface_shear.py --redraw                                   (the figure from the JSON)
    python validation/interface_shear.py --reanalyse           (the fit of the viscosities from the stored profile)
    python validation/interface_shear.py --reanalyse --out results/interface_shear_matched.json \
        --buffer-viscosity results/random_walk_viscosity_w0.{1,25,5,75,9}_default_passes2.json
"""

import json
import os
import time

import numpy as np
from openmm import unit

import openmm_mpc
from openmm_mpc import BodyForce
from openmm_mpc._units import PASCAL_SECOND_PER_MD_VISCOSITY as PA_S
from openmm_mpc.run.figures import region_spans, shade_regions
from openmm_mpc.run.progress import StepProgress
from openmm_mpc.transport.campaigns.shear import forced_amplitude, steady_shear_profile
from openmm_mpc.transport.matching import SEED_VISCOSITY_PA_S

from _common import parser_for, prepare_outputs, replacing

HERE = os.path.dirname(os.path.abspath(__file__))
N_BLOCKS = 10
GRID_POINTS = 2240  # the fine grid of the computed profiles (0.005 nm); every STORED-th point is stored
STORED = 8


class ShearProbe:
    """Reporter at every kick step, after the kick's reporter: it sees the state from before the kick."""

    def __init__(self, scene, interval, bins):
        self.interval, self.bins = interval, bins
        self.length, self.mass = scene.box.x, scene.lennard_jones.mass
        self.k = 2.0 * np.pi / self.length
        self.amplitudes, self.sine, self.temperatures, self.profiles = [], [], [], []

    def describeNextReport(self, simulation):
        return {"steps": self.interval - simulation.currentStep % self.interval, "periodic": False,
                "include": ["positions", "velocities"]}

    def report(self, simulation, state):
        x = np.mod(state.getPositions(asNumpy=True).value_in_unit(unit.nanometer)[:, 0], self.length)
        v = state.getVelocities(asNumpy=True).value_in_unit(unit.nanometer / unit.picosecond)
        self.amplitudes.append(2.0 * np.mean(v[:, 1] * np.cos(self.k * x)))
        self.sine.append(2.0 * np.mean(v[:, 1] * np.sin(self.k * x)))
        kinetic = 0.5 * self.mass * np.mean(v[:, 0] ** 2 + v[:, 2] ** 2)  # 2 of the 3 components: k_B T
        self.temperatures.append(kinetic / openmm_mpc._units.BOLTZMANN)
        index = np.minimum((x / self.length * self.bins).astype(int), self.bins - 1)
        sums = np.bincount(index, weights=v[:, 1], minlength=self.bins)
        counts = np.bincount(index, minlength=self.bins)
        self.profiles.append(np.stack([sums, counts]))


def blocked(values, n_blocks=N_BLOCKS):
    """Mean and standard error over ``n_blocks`` consecutive blocks (of the first axis)."""
    values = np.asarray(values, dtype=float)
    usable = len(values) // n_blocks * n_blocks
    blocks = values[:usable].reshape(n_blocks, -1, *values.shape[1:]).mean(1)
    return blocks.mean(0), blocks.std(0, ddof=1) / np.sqrt(n_blocks), blocks


def stored_viscosities(mass_density, lj_path, mpc_path):
    """{fluid: (η, error)} in amu/(nm ps) from stored measurements: the target, the MPC fluid's η
    by periodic forcing (``mpc_path``: a ``match --measured`` JSON, or the older mpc_viscosity.json
    whose matched set is weighted over its boxes) and the LJ fluid's by Green–Kubo (``lj_path``)."""
    with open(mpc_path) as stream:
        stored = json.load(stream)
    if isinstance(stored, dict):  # match --measured: the confirmed set's periodic-forcing η
        mpc = (stored["eta_Pa_s"] / PA_S, stored["eta_measured_error_Pa_s"] / PA_S)
    else:
        matched = {entry["set"]: entry for entry in stored}["matched"]
        nu = np.array([v["nu_nm2_per_ps"] for v in matched["viscosity"]])
        weights = np.array([v["nu_error"] ** -2 for v in matched["viscosity"]])
        mpc = (float(np.sum(weights * nu) / weights.sum()) * mass_density, float(weights.sum() ** -0.5) * mass_density)
    with open(lj_path) as stream:
        lj = json.load(stream)
    return {"target": (SEED_VISCOSITY_PA_S / PA_S, 0.0), "mpc": mpc,
            "lj": (lj["eta_Pa_s"] / PA_S, lj["eta_error_Pa_s"] / PA_S)}


def buffer_viscosities(paths, mass_density):
    """[(w, η, error)] in amu/(nm ps) of constant-w fluids from stored periodic-forcing runs
    (random_walk_viscosity.py JSON, ``ConstantIdentity`` systems), sorted by w."""
    points = []
    for path in paths:
        with open(path) as stream:
            stored = json.load(stream)
        if stored["identity"].get("mode") != "constant":
            raise SystemExit(f"--buffer-viscosity: {path} is not a constant-w fluid ({stored['identity']})")
        if not 0.0 < stored["identity"]["weight"] < 1.0:
            raise SystemExit(f"--buffer-viscosity: {path} has w = {stored['identity']['weight']}; the bulk fluids "
                             "(w = 0, 1) come from --mpc-viscosity and --lj-transport")
        rho = stored.get("mass_density_amu_per_nm3", mass_density)
        points.append((float(stored["identity"]["weight"]), stored["nu_nm2_per_ps"] * rho, stored["nu_error"] * rho))
    return sorted(points)


def weight_at(scene, x):
    """The switching weight w at the positions ``x`` along the box's x axis (nm)."""
    positions = np.zeros((len(x), 3))
    positions[:, 0] = x
    return scene.geometry.switching_weight(positions, scene.box.lengths)


def grid_and_weight(scene, points=GRID_POINTS):
    """A uniform grid over [0, L_x) (nm) and the switching weight w on it."""
    grid = np.arange(points) * scene.box.x / points
    return grid, weight_at(scene, grid)


def predictions(scene, acceleration, tau, viscosities, points=GRID_POINTS):
    """The homogeneous and composite profiles on a fine grid (before-kick values, nm/ps)."""
    length = scene.box.x
    k = 2.0 * np.pi / length
    rho = scene.state.number_density * scene.lennard_jones.mass
    grid, w = grid_and_weight(scene, points)
    curves = {}
    for name in ("target", "mpc", "lj"):
        eta = viscosities[name][0]
        curves[name] = forced_amplitude(acceleration, eta / rho, k, tau) * np.cos(k * grid)
    target_factor = forced_amplitude(acceleration, viscosities["target"][0] / rho, k, tau) / (
        acceleration * rho / (viscosities["target"][0] * k**2))
    lj, lj_error = viscosities["lj"]
    for name, eta_lj in (("composite", lj), ("composite_lj_low", lj - lj_error), ("composite_lj_high", lj + lj_error),
                         ("half", 0.5 * viscosities["mpc"][0])):
        eta = w * eta_lj + (1 - w) * viscosities["mpc"][0]
        curves[name] = steady_shear_profile(grid, eta, rho, acceleration, length) * target_factor
    if viscosities.get("buffer"):
        # η(w) measured: piecewise linear through the MPC fluid (w = 0), the constant-w fluids, the LJ fluid (w = 1).
        weights = [0.0] + [point[0] for point in viscosities["buffer"]] + [1.0]
        etas = [viscosities["mpc"][0]] + [point[1] for point in viscosities["buffer"]] + [lj]
        curves["composite_measured_buffer"] = steady_shear_profile(grid, np.interp(w, weights, etas), rho,
                                                                   acceleration, length) * target_factor
    return grid, curves


def fit_viscosities(scene, result, tau, points=GRID_POINTS):
    """η of the slab and of the MPC fluid that the measured profile implies: the composite profile
    (η(x) = w η_slab + (1 − w) η_MPC, :func:`steady_shear_profile`, before-kick factor of η_MPC)
    least-squares fitted to the binned profile with its block errors. Returns the derived fields
    (Pa s); the errors treat the bins as independent, which neighbouring bins are not."""
    from scipy.optimize import least_squares

    x, profile, error = (np.array(result[key]) for key in ("_x", "_profile", "_profile_error"))
    length, acceleration = scene.box.x, result["acceleration_nm_per_ps2"]
    k, rho = 2.0 * np.pi / length, scene.state.number_density * scene.lennard_jones.mass
    grid, w = grid_and_weight(scene, points)

    def _fitted_curve(parameters):
        slab, mpc = parameters
        decay = mpc / rho * k**2 * tau
        return steady_shear_profile(grid, w * slab + (1 - w) * mpc, rho, acceleration, length) * decay / np.expm1(decay)

    def model(parameters):
        return np.interp(x, grid, _fitted_curve(parameters), period=length)

    start = SEED_VISCOSITY_PA_S / PA_S
    two = least_squares(lambda q: (model(q) - profile) / error, [start, start])
    one = least_squares(lambda q: (model([q[0], q[0]]) - profile) / error, [start])
    covariance = np.linalg.inv(two.jac.T @ two.jac)
    errors = np.sqrt(np.diag(covariance))
    return {"fit_eta_slab_Pa_s": float(two.x[0] * PA_S), "fit_eta_slab_error": float(errors[0] * PA_S),
            "fit_eta_mpc_Pa_s": float(two.x[1] * PA_S), "fit_eta_mpc_error": float(errors[1] * PA_S),
            "fit_correlation": float(covariance[0, 1] / np.sqrt(covariance[0, 0] * covariance[1, 1])),
            "fit_chi2": float(np.sum(two.fun**2)), "fit_dof": int(x.size - 2),
            "fit_homogeneous_eta_Pa_s": float(one.x[0] * PA_S), "fit_homogeneous_chi2": float(np.sum(one.fun**2)),
            "_curve_fitted": _fitted_curve(two.x)[::STORED].tolist()}


def reference_terms(scene, acceleration, tau, viscosities, centres, amplitude, amplitude_error, profile=None,
                    error=None):
    """What the stored viscosities predict, against the measured amplitude: the homogeneous
    amplitudes, the composite profile and its departure from a cosine (the mismatch signature)."""
    k = 2.0 * np.pi / scene.box.x
    grid, curves = predictions(scene, acceleration, tau, viscosities)
    rho = scene.state.number_density * scene.lennard_jones.mass
    predicted = {name: float(forced_amplitude(acceleration, viscosities[name][0] / rho, k, tau))
                 for name in ("target", "mpc", "lj")}
    composite_bins = np.interp(centres, grid, curves["composite"], period=scene.box.x)
    composite_cosine = 2 * np.mean(composite_bins * np.cos(k * centres)) * np.cos(k * centres)
    half_amplitude = 2 * np.mean(curves["half"] * np.cos(k * grid))
    # χ² of the measured bins against each computed profile as it stands (amplitude and shape).
    chi2 = {name: float(np.sum(((np.interp(centres, grid, curves[name], period=scene.box.x) - profile) / error) ** 2))
            for name in ("target", "composite", "composite_measured_buffer") if name in curves and profile is not None}
    return {"predicted_amplitude_nm_per_ps": predicted,
            "amplitude_over_target": float(amplitude / predicted["target"]),
            "amplitude_over_target_error": float(amplitude_error / predicted["target"]),
            "eta_amu_per_nm_ps": {name: list(value) for name, value in viscosities.items()},
            "composite_max_deviation_over_amplitude": float(np.max(np.abs(composite_bins - composite_cosine))
                                                             / abs(predicted["target"])),
            "composite_amplitude_over_target": float(2 * np.mean(curves["composite"] * np.cos(k * grid))
                                                     / predicted["target"]),
            "half_lj_eta_amplitude_over_target": float(half_amplitude / predicted["target"]),
            "chi2_of_profile_against": chi2,
            "half_lj_eta_max_deviation_over_amplitude": float(np.max(np.abs(
                curves["half"] - half_amplitude * np.cos(k * grid))) / abs(predicted["target"])),
            "_grid": grid[::STORED].tolist(), **{f"_curve_{name}": curve[::STORED].tolist() for name, curve in curves.items()}}


def analyse(scene, probe, acceleration, tau, wall, sampled_ps, viscosities):
    amplitude, amplitude_error, _ = blocked(probe.amplitudes)
    sine, sine_error, _ = blocked(probe.sine)
    profiles = np.array(probe.profiles)  # frames × (sums, counts) × bins
    _, _, sums = blocked(profiles[:, 0])
    _, _, counts = blocked(profiles[:, 1])
    per_block = sums / counts
    profile, profile_error = per_block.mean(0), per_block.std(0, ddof=1) / np.sqrt(N_BLOCKS)
    centres = (np.arange(probe.bins) + 0.5) * scene.box.x / probe.bins
    k = probe.k
    cosine = amplitude * np.cos(k * centres)
    chi2 = float(np.sum(((profile - cosine) / profile_error) ** 2))
    w = weight_at(scene, centres)
    buffer = (w > 0) & (w < 1)
    temperature, temperature_error, _ = blocked(probe.temperatures)
    result = {"scene": "Scene.default_with_buffer_force() + BodyForce(cosine)", "n_particles": scene.n_particles,
              "acceleration_nm_per_ps2": acceleration, "kick_interval_ps": tau, "sampled_ps": sampled_ps,
              "kicks_sampled": len(probe.amplitudes), "n_blocks": N_BLOCKS, "wall_seconds": wall,
              "amplitude_nm_per_ps": float(amplitude), "amplitude_error": float(amplitude_error),
              "sine_amplitude_nm_per_ps": float(sine), "sine_amplitude_error": float(sine_error),
              "profile_chi2": chi2, "profile_bins": probe.bins,
              "max_buffer_deviation_over_error": float(np.max(np.abs(profile - cosine)[buffer] / profile_error[buffer])),
              "max_buffer_deviation_over_amplitude": float(np.max(np.abs(profile - cosine)[buffer]) / abs(amplitude)),
              "temperature_xz_K": float(temperature), "temperature_xz_error": float(temperature_error),
              "_x": centres.tolist(), "_profile": profile.tolist(), "_profile_error": profile_error.tolist()}
    result.update(reference_terms(scene, acceleration, tau, viscosities, centres, amplitude, amplitude_error,
                                  profile, profile_error))
    result.update(fit_viscosities(scene, result, tau))
    return result


def plot(result, scene, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    x, profile, error = (np.array(result[key]) for key in ("_x", "_profile", "_profile_error"))
    grid = np.array(result["_grid"])
    curves = {key[len("_curve_"):]: np.array(value) for key, value in result.items() if key.startswith("_curve_")}
    eta = result["eta_amu_per_nm_ps"]
    k = 2 * np.pi / scene.box.x
    figure, (top, bottom) = plt.subplots(2, 1, figsize=(8, 7.5), sharex=True, gridspec_kw={"height_ratios": [1.6, 1]})
    spans = region_spans(scene)
    for axis in (top, bottom):
        shade_regions(axis, spans)
    top.errorbar(x, profile, yerr=error, fmt="o", ms=3, color="k", label="measured ⟨v_y⟩(x), before a kick")
    styles = {"target": ("k-", f"homogeneous, target η = {eta['target'][0] * PA_S * 1e4:.2f}e-4 Pa s"),
              "mpc": ("C0--", f"MPC alone, η = {eta['mpc'][0] * PA_S * 1e4:.3f}e-4 (periodic forcing)"),
              "lj": ("C1--", f"LJ alone, η = ({eta['lj'][0] * PA_S * 1e4:.2f} ± {eta['lj'][1] * PA_S * 1e4:.2f})e-4 "
                             "(Green–Kubo)"),
              "composite": ("C3:", "LJ η in the slab, MPC η outside, w-weighted in the buffers (computed)"),
              "composite_measured_buffer": ("C5-", "the same with the measured η(w) of constant-w fluids (computed)"),
              "half": ("C4-.", "hypothetical: η_LJ = η_MPC / 2 (computed)")}
    for name, (style, label) in styles.items():
        if name not in curves:
            continue
        top.plot(grid, curves[name], style, lw=1.2, label=label)
    if "fitted" in curves:
        top.plot(grid, curves["fitted"], "C2-", lw=1.0, alpha=0.8,
                 label=f"fit: η_slab = {result['fit_eta_slab_Pa_s'] * 1e4:.2f}e-4, η_MPC = "
                       f"{result['fit_eta_mpc_Pa_s'] * 1e4:.3f}e-4 (χ² {result['fit_chi2']:.0f}/{result['fit_dof']})")
    top.fill_between(grid, curves["composite_lj_low"], curves["composite_lj_high"], color="C3", alpha=0.15, lw=0,
                     label="the same with η_LJ ± 1 error bar")
    top.set_ylabel("v_y (nm/ps)")
    top.legend(fontsize=6.5, loc="upper center")
    top.set_title(f"cosine drive A = {result['acceleration_nm_per_ps2']:.3g} nm/ps², {result['sampled_ps']:g} ps sampled: "
                  f"U/U_target = {result['amplitude_over_target']:.3f} ± {result['amplitude_over_target_error']:.3f}, "
                  f"χ²/bins = {result['profile_chi2'] / result['profile_bins']:.2f}", fontsize=8)
    amplitude = result["amplitude_nm_per_ps"]
    bottom.errorbar(x, profile - amplitude * np.cos(k * x), yerr=error, fmt="o", ms=3, color="k",
                    label="measured − its best cosine U cos kx")
    for name, style, width, label in (("composite", "C3:", 1.2, "composite − its best cosine (the mismatch signature)"),
                                      ("composite_lj_low", "C3-", 0.5, None), ("composite_lj_high", "C3-", 0.5, None),
                                      ("half", "C4-.", 1.0, "η_LJ = η_MPC / 2 − its best cosine"),
                                      ("composite_measured_buffer", "C5-", 1.2, "measured η(w) − its best cosine"),
                                      ("fitted", "C2-", 1.0, "the fit − its best cosine")):
        if name not in curves:
            continue
        curve = curves[name]
        bottom.plot(grid, curve - 2 * np.mean(curve * np.cos(k * grid)) * np.cos(k * grid), style, lw=width, label=label)
    bottom.axhline(0, color="0.3", lw=0.6)
    bottom.set_xlabel("x (nm)"), bottom.set_ylabel("departure from a cosine (nm/ps)")
    bottom.legend(fontsize=6, loc="lower right", ncol=2)
    figure.tight_layout()
    with replacing(path):
        figure.savefig(path, dpi=120)
    plt.close(figure)


def main():
    parser = parser_for(__doc__)
    parser.add_argument("--sample-ps", type=float, default=6000.0, help="sampled time after the transient, ps")
    parser.add_argument("--transient-ps", type=float, default=150.0,
                        help="time before sampling, ps (default 150: about 6 decay times of the flow)")
    parser.add_argument("--flow-fraction", type=float, default=0.2,
                        help="wanted amplitude over the thermal speed sqrt(kT/m) (default 0.2; A follows from the target η)")
    parser.add_argument("--bins", type=int, default=32, help="profile bins along x (default 32: 0.35 nm)")
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--seed", type=int, default=None)
    parser.add_argument("--out", default=os.path.join(HERE, "results", "interface_shear.json"))
    parser.add_argument("--figure", default=os.path.join(HERE, "..", "docs", "figures", "interface_shear.png"))
    parser.add_argument("--redraw", action="store_true", help="draw --figure from the stored --out and run nothing")
    parser.add_argument("--lj-transport", default=os.path.join(HERE, "results", "lj_transport_rho0.79_T154.json"),
                        help="the LJ fluid's stored Green–Kubo η (default: the default scene's state point, §2d)")
    parser.add_argument("--mpc-viscosity", default=os.path.join(HERE, "results", "mpc_match_default_rho0.79_T154.json"),
                        help="the MPC fluid's stored periodic-forcing η (default: the default scene's match, §3d)")
    parser.add_argument("--buffer-viscosity", nargs="+", default=[], metavar="JSON",
                        help="stored periodic-forcing runs of constant-w fluids (random_walk_viscosity.py): the "
                             "composite profile with this measured η(w) in the buffers is computed too")
    parser.add_argument("--reanalyse", action="store_true",
                        help="recompute the fit of the viscosities from the profile stored in --out, rewrite it "
                             "and --figure, and run nothing")
    args = parser.parse_args()
    base = openmm_mpc.Scene.default_with_buffer_force().replace(platform="CPU", threads=args.threads,
                                                                **({"seed": args.seed} if args.seed is not None else {}))
    if args.redraw or args.reanalyse:
        prepare_outputs(args, args.figure, args.out if args.reanalyse else None)
        with open(args.out) as stream:
            result = json.load(stream)
        if args.reanalyse:
            rho = base.state.number_density * base.lennard_jones.mass
            viscosities = stored_viscosities(rho, args.lj_transport, args.mpc_viscosity)
            viscosities["buffer"] = buffer_viscosities(args.buffer_viscosity, rho)
            result.update(reference_terms(base, result["acceleration_nm_per_ps2"], result["kick_interval_ps"],
                                          viscosities, np.asarray(result["_x"]), result["amplitude_nm_per_ps"],
                                          result["amplitude_error"], np.asarray(result["_profile"]),
                                          np.asarray(result["_profile_error"])))
            result.update(fit_viscosities(base, result, result["kick_interval_ps"]))
            with replacing(args.out), open(args.out, "w") as stream:
                json.dump(result, stream, indent=1)
        plot(result, base, args.figure)
        return
    prepare_outputs(args, args.out, args.figure)
    rho = base.state.number_density * base.lennard_jones.mass
    k = 2 * np.pi / base.box.x
    nu_target = SEED_VISCOSITY_PA_S / PA_S / rho
    acceleration = args.flow_fraction * np.sqrt(base.kT / base.lennard_jones.mass) * nu_target * k**2
    scene = base.replace(body_force=BodyForce(acceleration, "cosine"))
    interval = scene.body_force.kick_interval(scene)
    tau = interval * scene.run.time_step
    model = openmm_mpc.build_model(scene)
    simulation = model.create_simulation()
    transient = int(round(args.transient_ps / tau)) * interval
    simulation.step(transient)
    probe = ShearProbe(scene, interval, args.bins)
    steps = int(round(args.sample_ps / tau)) * interval
    simulation.reporters += [probe, StepProgress(steps, "interface_shear")]
    wall = time.perf_counter()
    simulation.step(steps)
    wall = time.perf_counter() - wall
    viscosities = stored_viscosities(rho, args.lj_transport, args.mpc_viscosity)
    viscosities["buffer"] = buffer_viscosities(args.buffer_viscosity, rho)
    result = analyse(scene, probe, acceleration, tau, wall, steps * scene.run.time_step, viscosities)
    result.update(transient_ps=transient * scene.run.time_step, seed=scene.run.seed, threads=args.threads)
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    with replacing(args.out), open(args.out, "w") as stream:
        json.dump(result, stream, indent=1)
    plot(result, scene, args.figure)
    print(json.dumps({key: value for key, value in result.items() if not key.startswith("_")}, indent=1))


if __name__ == "__main__":
    main()
