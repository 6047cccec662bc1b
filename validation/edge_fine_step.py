"""Validation (issue 15, a prototype): one fine-scale Newton step on a sphere's buffer-force table.

The density at the core's edge of a 0.7 nm shell ripples with a period of about 0.3 nm (docs/validation.md
§11), on a scale that the iteration of ``openmm-mpc equilibrate`` smooths away. This step acts on that
scale only: with δ(r) = ρ/ρ0 − 1 from a ``profiles.py --subdivide`` result (its sub-shells, linearly
onto the table's nodes) and δ_fine = δ − (δ smoothed by a Gaussian of ``--smoothing`` nm),

    F_new(r) = F(r) − gain · kT · dδ_fine/dr     in the shell (R < r < R + b), F unchanged elsewhere,

the Newton step for a potential U → U + gain · kT · δ_fine (δρ/ρ = −S(k) δU/kT: gain ≈ 1/S(k) on that
scale). With ``--reach d`` the step also acts over R − d < r ≤ R, inside the core, tapered in by sin²
over d: into the table itself, for a scene whose buffer force reaches that far (``[buffer]
core_reach_nm``), or, with ``--edge-force-out``, into a second table that ``profiles.py --edge-force``
applies (the prototype before the plugin had the reach; ``--edge-force`` is its previous step's,
folded into the new table when there is no ``--edge-force-out``). Not a part of the package: the
prototype of a step the iteration could take.

With ``--level-structure-factor S0`` the step also moves the core's mean density δ_core (the mean of δ
over the sub-shells inside ``--level-core-radius``, which are of equal volume) to ρ0: a potential step
ΔU = kT δ_core / S0 across ``--level-span a b`` (nm), put in as an outward force of sin² shape with
∫ F dr = ΔU. It belongs where w ≈ 1, where the LJ liquid is stiff (S0 its S(k → 0)); a step where the
fluid is soft would move that fluid instead of the core. ``--window a b`` puts the fine step on
a < r < b only, ramped by sin² over 0.05 nm at both ends, for a ripple that the reach's taper would
leave out (the reach ramps the step in over all of d). ``--bridge a b`` replaces the table on
a < r < b by the straight line between its values at a and b (for a notch narrower than any profile
resolves, such as the one the reach tables carry at R), and puts the change in ∫ F dr back as a sin²
force over ``--level-span``, so that the potential difference across the table stays as it was.

    python validation/edge_fine_step.py --config validation/scenes/polymer_sphere_2p3.toml \\
        --table examples/polymer_in_sphere_buffer_force.csv --profile P.json --gain 1.0 --out NEW.csv
    (under a second; then profiles.py --table NEW.csv measures it)
"""

import json

import numpy as np
from openmm import unit
from scipy.ndimage import gaussian_filter1d

import openmm_mpc
from openmm_mpc._units import BOLTZMANN
from openmm_mpc.buffer.iteration import read_table, write_table

from _common import parser_for, prepare_outputs


def fine_step(grid, force, profile, geometry, temperature, density, gain, smoothing, edge_force=None, reach=0.0,
              window=None):
    """The stepped table on ``grid`` (nm) from ``force`` (kJ/mol/nm) and a profiles.py result ``profile``,
    and the stepped edge force (``edge_force``, on the same grid; zero when None) over ``reach`` nm inside R.
    With ``window`` (start, end in nm) the step acts only there, ramped in and out by sin² over
    ``WINDOW_RAMP_NM``, and into the table whatever the shell and the reach."""
    delta = np.interp(grid, profile["sub_bin_r_nm"], np.asarray(profile["sub_bin_density_nm3"]) / density - 1.0)
    spacing = grid[1] - grid[0]
    fine = delta - gaussian_filter1d(delta, smoothing / spacing)
    step = -gain * BOLTZMANN * temperature * np.gradient(fine, spacing)
    stepped = np.array(force, dtype=float)
    if window is not None:
        start, end = window
        ramp = np.clip(np.minimum(grid - start, end - grid) / WINDOW_RAMP_NM, 0.0, 1.0)
        return stepped + np.sin(0.5 * np.pi * ramp) ** 2 * step, np.zeros_like(stepped)
    radius = geometry.atomistic_radius
    shell = (grid > radius) & (grid < geometry.outer_radius)
    stepped[shell] += step[shell]
    edge = np.zeros_like(stepped) if edge_force is None else np.array(edge_force, dtype=float)
    if reach > 0:
        inside = (grid > radius - reach) & (grid <= radius)
        edge[inside] += np.sin(0.5 * np.pi * (grid[inside] - (radius - reach)) / reach) ** 2 * step[inside]
    return stepped, edge


#: nm: how far a --window's step ramps in and out.
WINDOW_RAMP_NM = 0.05


def bridge(grid, force, start, end):
    """``force`` with the nodes strictly between ``start`` and ``end`` (nm) on the line between its values there,
    and the change in ∫ F dr (kJ/mol)."""
    first, last = int(np.argmin(np.abs(grid - start))), int(np.argmin(np.abs(grid - end)))
    bridged = np.array(force, dtype=float)
    bridged[first:last + 1] = np.interp(grid[first:last + 1], grid[[first, last]], bridged[[first, last]])
    return bridged, float(np.trapezoid(bridged - force, grid))


def sin2_force(grid, potential_step, span):
    """An outward force of sin² shape on ``span`` (nm) whose integral is ``potential_step`` (kJ/mol)."""
    start, end = span
    bump = np.where((grid > start) & (grid < end), np.sin(np.pi * (grid - start) / (end - start)) ** 2, 0.0)
    return 2.0 * potential_step / (end - start) * bump


def level_step(grid, profile, density, temperature, structure_factor, core_radius, span):
    """The outward force (kJ/mol/nm, on ``grid``) that lowers the core's mean density to ``density``, and ΔU."""
    r = np.asarray(profile["sub_bin_r_nm"])
    inside = r < core_radius
    if not inside.any():
        raise SystemExit("--level-core-radius: no sub-shell lies inside it")
    core_excess = float(np.mean(np.asarray(profile["sub_bin_density_nm3"])[inside]) / density - 1.0)
    potential_step = BOLTZMANN * temperature * core_excess / structure_factor
    return sin2_force(grid, potential_step, span), core_excess, potential_step


def main():
    parser = parser_for(__doc__, progress=False)
    parser.add_argument("--config", required=True, help="the sphere scene TOML the profile was measured in")
    parser.add_argument("--table", required=True, help="the table CSV the profile was measured with")
    parser.add_argument("--profile", required=True, help="profiles.py result JSON, run with --subdivide")
    parser.add_argument("--gain", type=float, default=1.0, help="the step's gain, about 1/S(k) (default 1; 0: none)")
    parser.add_argument("--smoothing", type=float, default=0.1, help="nm: what is longer is left alone (default 0.1)")
    parser.add_argument("--out", required=True, help="the new table CSV")
    parser.add_argument("--reach", type=float, default=0.0, help="nm: the step also inside the core this far (default 0)")
    parser.add_argument("--edge-force", default=None,
                        help="the edge force the profile was measured with (profiles.py --edge-force)")
    parser.add_argument("--edge-force-out", default=None,
                        help="with --reach: the new edge force CSV (default: the step goes into --out)")
    parser.add_argument("--window", type=float, nargs=2, default=None, metavar=("START", "END"),
                        help="nm: the fine step only here (ramped over 0.05 nm), whatever the shell and reach")
    parser.add_argument("--bridge", type=float, nargs=2, default=None, metavar=("START", "END"),
                        help="nm: the table on a straight line here, its change in the integral put back over "
                             "--level-span")
    parser.add_argument("--level-structure-factor", type=float, default=None,
                        help="S(0) of the core's liquid: also step the core's mean density to rho0 (default: no)")
    parser.add_argument("--level-core-radius", type=float, default=None,
                        help="nm: the core's mean density is taken inside it (needed with --level-structure-factor)")
    parser.add_argument("--level-span", type=float, nargs=2, default=None, metavar=("START", "END"),
                        help="nm: where the level's step and a --bridge's change are put (needed with either)")
    args = parser.parse_args()
    if args.level_span is not None and not 0 < args.level_span[0] < args.level_span[1]:
        raise SystemExit("--level-span: needs 0 < START < END")
    if args.level_structure_factor is not None:
        if not args.level_structure_factor > 0:
            raise SystemExit("--level-structure-factor: must be > 0")
        if args.level_core_radius is None or args.level_span is None:
            raise SystemExit("--level-structure-factor: needs --level-core-radius and --level-span")
    if not args.gain >= 0 or not args.smoothing > 0 or not args.reach >= 0:
        raise SystemExit("--gain, --reach: must be >= 0 (gain 0: no step, --edge-force folded in); --smoothing: > 0")
    if args.bridge is not None and (args.level_span is None or not 0 < args.bridge[0] < args.bridge[1]):
        raise SystemExit("--bridge: needs 0 < START < END and --level-span")
    if args.window is not None and (args.reach or args.edge_force_out or
                                    not 0 < args.window[0] < args.window[1] - 2 * WINDOW_RAMP_NM):
        raise SystemExit("--window: START < END - 0.1 nm, and not with --reach or --edge-force-out")
    if args.edge_force_out and not args.reach:
        raise SystemExit("--edge-force-out: only with --reach")
    prepare_outputs(args, args.out, args.edge_force_out)
    scene = openmm_mpc.Scene.from_toml(args.config)
    if not hasattr(scene.geometry, "atomistic_radius"):
        raise SystemExit("--config: needs a sphere scene")
    with open(args.profile) as stream:
        profile = json.load(stream)
    if "sub_bin_r_nm" not in profile:
        raise SystemExit("--profile: no sub-shells in it; run profiles.py with --subdivide")
    grid, force = read_table(args.table)
    grid = grid.value_in_unit(unit.nanometer)
    force = force.value_in_unit(unit.kilojoule_per_mole / unit.nanometer)
    edge = None
    if args.edge_force:
        edge_grid, edge = read_table(args.edge_force)
        edge = np.interp(grid, edge_grid.value_in_unit(unit.nanometer),
                         edge.value_in_unit(unit.kilojoule_per_mole / unit.nanometer))
    stepped, edge_stepped = fine_step(grid, force, profile, scene.geometry, scene.state.temperature,
                                      scene.state.number_density, args.gain, args.smoothing, edge, args.reach,
                                      args.window)
    if not args.edge_force_out:  # one table, for a buffer force that reaches into the core itself
        stepped = stepped + edge_stepped
    if args.bridge is not None:
        stepped, change = bridge(grid, stepped, *args.bridge)
        stepped = stepped + sin2_force(grid, -change, args.level_span)
        print(f"bridged {args.bridge[0]}-{args.bridge[1]} nm: the integral changed by {change:+.3f} kJ/mol, "
              f"put back over {args.level_span[0]}-{args.level_span[1]} nm")
    if args.level_structure_factor is not None:
        level, core_excess, potential_step = level_step(
            grid, profile, scene.state.number_density, scene.state.temperature, args.level_structure_factor,
            args.level_core_radius, args.level_span)
        stepped = stepped + level
        print(f"core's mean density {100 * core_excess:+.2f}%: a step of {potential_step:.3f} kJ/mol "
              f"across {args.level_span[0]}-{args.level_span[1]} nm")
    write_table(args.out, grid, stepped, coordinate="r")
    print(f"{args.out}: largest change {np.abs(stepped - force).max():.3f} kJ/mol/nm")
    if args.edge_force_out:
        write_table(args.edge_force_out, grid, edge_stepped, coordinate="r")
        print(f"{args.edge_force_out}: largest value {np.abs(edge_stepped).max():.3f} kJ/mol/nm")


if __name__ == "__main__":
    main()
