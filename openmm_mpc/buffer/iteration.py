"""The thermodynamic (buffer) force: its table on disk and its iteration to a flat density.

F^(k+1)(x) = F^k(x) − c ∇ρ^k(x)  (Fritsch et al., PRL 108, 170602 (2012); docs/theory.md §8.2),
with ρ the number density profile along x, smoothed and made mirror-symmetric about the slab
centre before it is differentiated, the force kept only inside the buffers, and
c = relaxation / (n0² κ_T). A density excess ∇ρ pushes particles down the gradient with the
force that balances the pressure gradient ∇p = ∇ρ / (n κ_T) of a fluid of compressibility κ_T.

With ``taper="potential"`` the taper acts on the potential of the update instead of its force:
ΔV = t c (ρ − n0), ΔF = −∂ΔV. Inside the buffer this is the same update, and near its edges it adds
−c (ρ − n0) ∂t, so a uniform excess or deficit across a buffer (which has no gradient for the force
form to act on) is corrected too; the potential difference across each buffer is kept.

A liquid answers a potential of wavenumber k with δρ/ρ = −S(k) ΔV/k_BT: weakly at long wavelength
(S(0) = n k_BT κ_T ≪ 1 for the LJ liquid), strongly near the first peak of S(k) (2–3 at k ≈ 2π/σ). One gain
c is either too weak for the first or too strong for the second. With
``long_wavelength_compressibility`` κ_L the part of the profile smoothed over ``long_wavelength``
L (≫ σ) gets the gain c_L = relaxation/(n0² κ_L) instead of c: the update acts on
c (ρ_s − n0) + (c_L − c)(ρ_L − n0), ρ_s and ρ_L the profile smoothed over ``smoothing`` and L.

The profile the iteration acts on is binned at ``bin_width`` (:func:`run_iteration`). Bins of σ/2
cannot see a density alternation of period σ: its central difference vanishes, whatever the smoothing.

With ``atomistic_density_correction`` the atomistic region's mean density n_A (the profile's bins
with w = 1) is corrected too. Neither taper reaches it: the update vanishes at the buffer's inner
edge, so a uniform excess of the core with a dip just outside it stays (a sphere's 0.7 nm shell
holds its core about 3% dense). The update then adds the potential ΔV_A w(x), ΔV_A = c_L (n_A − n0)
(c_L the long-wavelength gain where set, else c): it raises the whole atomistic region by ΔV_A
against the MPC fluid, with a force −ΔV_A ∂w that is spread over the buffer and, for cos² switching,
vanishes at its edges.

For a sphere the same rule acts on the radial force, F_r^(k+1)(r) = F_r^k(r) − c ∂_r ρ^k(r), with
ρ(r) binned in the reporter's shells of equal volume (so each bin's density is its count over one
and the same volume), smoothed with a Gaussian in r and differentiated in r on the non-uniform
shell centres (:func:`smooth_nonuniform`, ``numpy.gradient``). The balance n F = ∇p is local, so
the prefactor c is the slab's.
"""

import dataclasses

import numpy as np
from openmm import unit
from scipy.ndimage import gaussian_filter1d

from openmm_mpc._units import BOLTZMANN, kinetic_temperature, to_md_array
from openmm_mpc.buffer.settings import IterationSettings, profile_bin_width  # noqa: F401 (their home before)
from openmm_mpc.physics.geometry import SlabGeometry, SphereGeometry

#: Header of a table along a slab's x.
TABLE_HEADER = "x_nm,force_kJ_per_mol_nm"
#: Header of each table by its coordinate: x along a slab, the radial r of a sphere.
TABLE_HEADERS = {"x": TABLE_HEADER, "r": "r_nm,force_kJ_per_mol_nm"}


def write_table(path, x, force_x, coordinate="x"):
    """Write a force table as CSV with its coordinate and units in the header (atomically).

    Parameters
    ----------
    path : str or path-like
        The CSV file.
    x : Quantity or array-like
        The coordinate of each row, nm.
    force_x : Quantity or array-like
        F at each row, kJ/(mol nm): F_x along a slab's x, the outward F_r of a sphere.
    coordinate : {"x", "r"}
        Which coordinate ``x`` is (the header's first column); default "x".
    """
    from openmm_mpc.run.output import write_atomically

    if coordinate not in TABLE_HEADERS:
        raise ValueError(f"coordinate: must be one of {sorted(TABLE_HEADERS)}, got {coordinate!r}")
    x = to_md_array(x, unit.nanometer, "x")
    force_x = to_md_array(force_x, unit.kilojoule_per_mole / unit.nanometer, "force_x")
    lines = [TABLE_HEADERS[coordinate]] + [f"{a:.10g},{b:.10g}" for a, b in zip(x, force_x)]
    write_atomically(path, "\n".join(lines) + "\n")


def table_coordinate(path):
    """The coordinate ("x" or "r") a table file's header names, or None if it names neither."""
    with open(path) as stream:
        header = stream.readline().strip()
    return next((name for name, known in TABLE_HEADERS.items() if header == known), None)


def read_table(path, coordinate=None):
    """Read a table written by :func:`write_table`: (q, F) as Quantities (nm, kJ/(mol nm)).

    Parameters
    ----------
    path : str or path-like
        The CSV file.
    coordinate : {"x", "r"} or None
        The coordinate the header must name; None (default): either.
    """
    found = table_coordinate(path)
    expected = [TABLE_HEADERS[coordinate]] if coordinate is not None else list(TABLE_HEADERS.values())
    if found is None or TABLE_HEADERS[found] not in expected:
        wanted = " or ".join(repr(header) for header in expected)
        raise ValueError(f"buffer_force_table: {path} does not start with the header {wanted}")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return data[:, 0] * unit.nanometer, data[:, 1] * unit.kilojoule_per_mole / unit.nanometer


def smooth_nonuniform(profile, centers, sigma, truncate=4.0):
    """Gaussian smoothing of a profile sampled on sorted, non-uniform ``centers`` (nm).

    Each value becomes the value at q_i of the straight line fitted to the samples by weighted
    least squares, with weights K(q_j − q_i) Δq_j: K a Gaussian of standard deviation ``sigma``
    cut at ``truncate`` σ (as ``gaussian_filter1d``) and Δq_j the width each sample stands for
    (half-way to its neighbours), so that it is a convolution in q and not an average over
    samples, which would lean towards where they are dense. On a uniform grid away from the ends
    this is the plain Gaussian filter (the kernel's first moment vanishes); unlike a renormalised
    filter it keeps a linear profile linear at the ends of the range and across changes of
    spacing, so its slope is not biased there. Where only one sample is under the kernel the
    sample is kept.
    """
    centers = np.asarray(centers, dtype=float)
    profile = np.asarray(profile, dtype=float)
    if centers.size < 2:
        return profile.copy()
    mid = 0.5 * (centers[1:] + centers[:-1])
    edges = np.concatenate([[2.0 * centers[0] - mid[0]], mid, [2.0 * centers[-1] - mid[-1]]])
    offset = centers[None, :] - centers[:, None]
    weight = np.where(np.abs(offset) <= truncate * sigma, np.exp(-0.5 * (offset / sigma) ** 2), 0.0)
    weight *= np.diff(edges)[None, :]
    s0, s1, s2 = weight.sum(1), (weight * offset).sum(1), (weight * offset**2).sum(1)
    t0, t1 = weight @ profile, (weight * offset) @ profile
    determinant = s0 * s2 - s1 * s1
    # det ≥ 0 (Cauchy–Schwarz), 0 only with a single sample under the kernel: then the sample itself.
    fitted = determinant > 1e-12 * s0 * s2
    with np.errstate(invalid="ignore", divide="ignore"):
        line = (s2 * t0 - s1 * t1) / determinant
    return np.where(fitted, line, t0 / s0)


def mirror_symmetric(profile, bin_centers, center, box_x):
    """Average a periodic profile with its mirror image about x = center (linear interpolation)."""
    mirrored_x = np.mod(2.0 * center - bin_centers, box_x)
    mirrored = np.interp(mirrored_x, bin_centers, profile, period=box_x)
    return 0.5 * (profile + mirrored)


@dataclasses.dataclass
class IterationResult:
    """One step of the iteration: the profile it measured and the force it produced."""

    iteration: int
    max_density_deviation: float
    max_density_deviation_in_buffer: float
    density: np.ndarray
    density_error: np.ndarray
    force: np.ndarray
    #: Centres of the profile's bins, nm (the coordinate of ``density``).
    bin_centers: np.ndarray = None


class ThermodynamicForceIteration:
    """Iterates the buffer force of a running coupled simulation until the density is flat.

    Along a slab's x (profile mirror-symmetrised about the centre, periodic smoothing) or along a
    sphere's r (the reporter's equal-volume shells, smoothed and differentiated in r on their
    non-uniform centres); the update, taper, relaxation, backtracking and convergence rules are the same.

    Parameters
    ----------
    model : CoupledModel
        Must have a buffer (position identity with buffer_width > 0).
    compressibility : Quantity or float or None
        κ_T in nm³ mol/kJ; None (default) takes the ideal-gas value 1/(n0 k_B T), the more
        compressible of the two fluids, so that the update does not overshoot where the LJ
        liquid is stiffer.
    relaxation : float
        Under-relaxation factor in (0, 1]; default 0.5.
    smoothing : Quantity or float
        Standard deviation of the Gaussian smoothing of ρ before differentiating, nm; default 0.2 nm.
    tolerance : float
        Stop when max |ρ(x)/ρ0 − 1| over the (smoothed, symmetrised) profile is below it; default 0.02.
    edge_taper : Quantity or float
        Each update is ramped linearly to zero over this distance from both edges of each buffer,
        nm; default 0.2 nm. A force that jumps at the buffer's edge piles particles up against it
        (a one-bin density spike that the smoothed profile does not see).
    backtrack_factor : float
        When a profile is worse than this factor times the best one so far, the iteration returns to
        the best force and halves the relaxation (the step overshot); default 1.5.
    long_wavelength_compressibility : Quantity or float or None
        κ_L, nm³ mol/kJ: the gain of the profile's long-wavelength part (smoothed over
        ``long_wavelength``) is relaxation/(n0² κ_L); None (default): the same gain as the rest.
    long_wavelength : Quantity or float
        Standard deviation of the smoothing that makes the long-wavelength part, nm; default 0.3 nm
        (it passes less than 1e-6 of a structure of period σ = 0.34 nm).
    taper : {"force", "potential"}
        What the edge taper t multiplies: "force" (default), ΔF = −t c ∂ρ; "potential", ΔV = t c (ρ − n0)
        and ΔF = −∂ΔV, which also removes a uniform excess or deficit across a buffer and keeps the
        potential difference across it (needs ``edge_taper`` > 0).
    atomistic_density_correction : bool
        Also correct the atomistic region's mean density n_A by the potential c (n_A − n0) w(x) (the
        long-wavelength gain where set), which changes the potential difference across the buffer;
        default False.

    Examples
    --------
    >>> iteration = ThermodynamicForceIteration(model, compressibility=0.013,
    ...                                         atomistic_density_correction=True)
    """

    def __init__(self, model, compressibility=None, relaxation=0.5, smoothing=0.2, tolerance=0.02, edge_taper=0.2,
                 backtrack_factor=1.5, long_wavelength_compressibility=None, long_wavelength=0.3, taper="force",
                 atomistic_density_correction=False):
        if model.buffer_force is None:
            raise ValueError("model: the scene has no buffer (position identity with buffer_width > 0 is needed)")
        scene = model.scene
        if not isinstance(scene.geometry, (SlabGeometry, SphereGeometry)):
            raise ValueError(f"model: the iteration works along a slab's x or a sphere's r; a "
                             f"{type(scene.geometry).__name__} is not supported")
        settings = IterationSettings(compressibility, relaxation, smoothing, tolerance, edge_taper, backtrack_factor,
                                     long_wavelength_compressibility, long_wavelength, taper,
                                     atomistic_density_correction)
        self.model = model
        self.n0 = scene.state.number_density
        kT = BOLTZMANN * scene.state.temperature
        self.compressibility = 1.0 / (self.n0 * kT) if settings.compressibility is None else settings.compressibility
        self.relaxation = settings.relaxation
        self.smoothing = settings.smoothing
        self.tolerance = settings.tolerance
        self.backtrack_factor = settings.backtrack_factor
        self.prefactor = self.relaxation / (self.n0**2 * self.compressibility)
        self.long_wavelength = settings.long_wavelength
        #: c_L of the long-wavelength part (None: the same as ``prefactor``).
        self.long_wavelength_prefactor = None if settings.long_wavelength_compressibility is None else (
            self.relaxation / (self.n0**2 * settings.long_wavelength_compressibility))
        self.grid = model.buffer_force.grid
        self.edge_taper = settings.edge_taper
        #: What the edge taper multiplies: "force" or "potential".
        self.taper_mode = settings.taper
        geometry = scene.geometry
        #: The table's coordinate, "x" (slab) or "r" (sphere): the profile key and the CSV header.
        self.coordinate = geometry.coordinate_name
        if isinstance(geometry, SphereGeometry):
            depth = self.grid - geometry.atomistic_radius
        else:
            depth = geometry.distance_from_center(self.grid, scene.box.lengths[0]) - 0.5 * geometry.atomistic_width
        to_edge = np.minimum(depth, geometry.buffer_width - depth)
        self.taper = np.clip(to_edge / self.edge_taper, 0.0, 1.0) if self.edge_taper > 0 else (to_edge > 0).astype(float)
        #: Whether each update also corrects the atomistic region's mean density.
        self.atomistic_density_correction = settings.atomistic_density_correction
        #: w on the table's grid: the shape over which the atomistic region's correction is spread.
        self.grid_weight = geometry.switching_weight(geometry.points_at(self.grid), scene.box.lengths)
        self.force = model.buffer_force.table.copy()
        self.history = []

    def update(self, reporter, context):
        """Apply one iteration from the profile accumulated in ``reporter`` (a ProfileReporter)."""
        scene = self.model.scene
        geometry = scene.geometry
        box_x = scene.box.lengths[0]
        profile = reporter.profiles()
        x = profile[f"{self.coordinate}_nm"]
        periodic = geometry.periodic_coordinate
        if periodic:
            bin_width = x[1] - x[0]
            density = mirror_symmetric(profile["number_density_nm3"], x, geometry.center, box_x)

            def smoothed(width):
                return gaussian_filter1d(density, width / bin_width, mode="wrap")
        else:
            def smoothed(width):
                return smooth_nonuniform(profile["number_density_nm3"], x, width)
        smooth = smoothed(self.smoothing)
        deviation = np.abs(smooth / self.n0 - 1)
        buffer_bins = geometry.in_buffer(geometry.points_at(x), scene.box.lengths)
        result = IterationResult(len(self.history), float(deviation.max()),
                                 float(deviation[buffer_bins].max()) if buffer_bins.any() else 0.0,
                                 smooth, profile["number_density_error"], self.force.copy(), np.asarray(x))
        best = self.best if self.history else None
        self.history.append(result)
        if result.max_density_deviation <= self.tolerance:
            return result
        if best is not None and result.max_density_deviation > self.backtrack_factor * best.max_density_deviation:
            # Clearly worse than the best so far (beyond sampling noise): the step overshot. Go back to
            # the best force and halve the step size.
            self.relaxation *= 0.5
            self.prefactor *= 0.5
            if self.long_wavelength_prefactor is not None:
                self.long_wavelength_prefactor *= 0.5
            self.force = best.force.copy()
        else:
            # where the table acts: the buffer, and the core's edge where the force reaches into it (the
            # taper is 0 there, so the values a reach was given are kept, not cleared)
            in_buffer = geometry.in_buffer(geometry.points_at(self.grid), scene.box.lengths,
                                           self.model.buffer_force.core_reach)
            # The update's potential on the profile's bins, kJ/mol: c (ρ_s − n0) (+ (c_L − c)(ρ_L − n0)).
            potential = self.prefactor * (smooth - self.n0)
            if self.long_wavelength_prefactor is not None:
                potential += (self.long_wavelength_prefactor - self.prefactor) * (
                    smoothed(self.long_wavelength) - self.n0)
            if self.taper_mode == "potential":
                # ΔV = t × potential on the table's grid (zero at both buffer edges), ΔF = −∂ΔV.
                on_grid = np.interp(self.grid, x, potential, period=box_x if periodic else None)
                increment = -np.gradient(self.taper * on_grid, self.grid)
            else:
                if periodic:
                    gradient = (np.roll(potential, -1) - np.roll(potential, 1)) / (2 * bin_width)
                    step = np.interp(self.grid, x, gradient, period=box_x)
                else:
                    # Second-order differences on the non-uniform shell centres (one-sided at the ends).
                    step = np.interp(self.grid, x, np.gradient(potential, x))
                # The taper scales the increment, not the accumulated force: tapering the sum at every
                # iteration would make F = −t s / (1 − t) the fixed point in the taper zones, i.e. leave
                # a density gradient s there for good.
                increment = -self.taper * step
            if self.atomistic_density_correction:
                atomistic = geometry.switching_weight(geometry.points_at(x), scene.box.lengths) >= 1.0
                if atomistic.any():  # ΔV_A w: the region raised (lowered) as a whole against the MPC fluid
                    gain = self.prefactor if self.long_wavelength_prefactor is None else self.long_wavelength_prefactor
                    level = gain * (np.mean(smooth[atomistic]) - self.n0)
                    increment = increment - np.gradient(level * self.grid_weight, self.grid)
            self.force = np.where(in_buffer, self.force + increment, 0.0)
        self.model.buffer_force.set_table(self.grid, self.force, context)
        return result

    @property
    def converged(self):
        return bool(self.history) and self.history[-1].max_density_deviation <= self.tolerance

    @property
    def best(self):
        """The iteration whose force gave the flattest measured profile (the converged one if any)."""
        return min(self.history, key=lambda item: item.max_density_deviation)


def run_iteration(model, simulation, iterations=10, equilibration_steps=500, sampling_steps=2000, sample_interval=20,
                  progress=None, bin_width=None, **options):
    """Iterate the buffer force in ``simulation`` until flat or ``iterations`` are done; returns the iteration.

    Each iteration runs ``equilibration_steps`` with the current force, then samples the profile
    every ``sample_interval`` steps for ``sampling_steps``, then updates the force. ``bin_width``
    (Quantity or float, nm) sets the profile's bins; None (default): the scene's (about σ/2). The
    other keywords go to :class:`ThermodynamicForceIteration`.
    """
    from openmm_mpc.analysis.reporters import ProfileReporter

    scene = model.scene
    bin_width = profile_bin_width(bin_width)
    n_bins = None if bin_width is None else scene.geometry.profile_bin_count(scene.box.lengths, bin_width)
    iteration = ThermodynamicForceIteration(model, **options)
    for index in range(iterations):
        simulation.step(equilibration_steps)
        reporter = ProfileReporter(model, sample_interval, n_bins=n_bins)
        simulation.reporters.append(reporter)
        simulation.step(sampling_steps)
        simulation.reporters.remove(reporter)
        result = iteration.update(reporter, simulation.context)
        if progress:
            state = simulation.context.getState(getVelocities=True)
            velocities = state.getVelocities(asNumpy=True).value_in_unit(unit.nanometer / unit.picosecond)
            momentum = np.linalg.norm(np.sum(model.masses[:, None] * velocities, axis=0)) / np.sqrt(
                model.masses.sum() * model.scene.lennard_jones.mass * model.scene.kT)
            progress(f"iteration {index}: max |rho/rho0 - 1| = {result.max_density_deviation:.4f} "
                     f"(buffer {result.max_density_deviation_in_buffer:.4f}); T = "
                     f"{kinetic_temperature(velocities, model.masses):.1f} K, |P| = {momentum:.3f} thermal")
        if iteration.converged:
            break
    return iteration
