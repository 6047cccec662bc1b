"""Measuring the transport coefficients of a scene's fluid by simulation, and reporting them.

:func:`measure_scene_transport` is what ``python -m openmm_mpc transport`` does.
"""

import json
import sys

from openmm_mpc._units import require_int
from openmm_mpc.run.output import write_json
from openmm_mpc.transport.campaigns.measure import measure_transport
from openmm_mpc.transport.matching import SEED_DIFFUSION, SEED_VISCOSITY_PA_S


#: Fewest frames per block of the error estimate (the Green-Kubo integrals need a few lags).
MIN_FRAMES_PER_BLOCK = 10


def check_transport_options(frames, frame_interval, equilibration, max_lag_ps, n_blocks, forcing_collisions):
    """ValueError naming the first option out of its range (the options of :func:`measure_scene_transport`)."""
    require_int(n_blocks, "blocks", minimum=1)
    require_int(frames, "frames", minimum=MIN_FRAMES_PER_BLOCK * n_blocks,
                what=f" ({MIN_FRAMES_PER_BLOCK} frames per block, {n_blocks} blocks)")
    require_int(frame_interval, "frame_interval", minimum=1)
    require_int(equilibration, "equilibration", minimum=0)
    require_int(forcing_collisions, "forcing_collisions", minimum=0)
    if max_lag_ps is not None and not max_lag_ps > 0:
        raise ValueError(f"max_lag: must be > 0 ps, got {max_lag_ps}")


def measured_summary(result):
    """The measured D and η of a :func:`measure_transport` result, with errors and misses of the targets.

    D is the VACF's plus the Yeh–Hummer term (``D_corrected_nm2_per_ps``, error of the VACF's); η is
    the periodic-forcing one where measured (MPC), else the result's own (Green–Kubo for LJ).
    ``*_vs_target`` are the relative differences from D = 0.0056 nm²/ps and η = 1.74e-4 Pa s.
    """
    forced = result.get("periodic_forcing")
    eta, eta_error, method = ((forced["eta_Pa_s"], forced["eta_error_Pa_s"], "periodic_forcing") if forced else
                              (result["eta_Pa_s"], result["eta_error_Pa_s"], result["eta_method"]))
    diffusion = result["D_corrected_nm2_per_ps"]
    return {"fluid": result["fluid"], "D_nm2_per_ps": diffusion, "D_error": result["D_vacf_error"],
            "D_vs_target": diffusion / SEED_DIFFUSION - 1, "eta_Pa_s": eta, "eta_error_Pa_s": eta_error,
            "eta_vs_target": eta / SEED_VISCOSITY_PA_S - 1, "eta_method": method,
            "temperature_K": result["temperature_K"]}


def summary_lines(summaries):
    """A table of measured summaries (:func:`measured_summary`), one row per fluid, as text lines."""
    lines = [f"{'fluid':8}{'D (nm^2/ps)':>24}{'vs target':>11}{'eta (1e-4 Pa s)':>22}{'vs target':>11}  eta by, T"]
    for row in summaries:
        lines.append(f"{row['fluid']:8}{row['D_nm2_per_ps']:>13.6f} ± {row['D_error']:<8.6f}{row['D_vs_target']:>+10.1%}"
                     f"{row['eta_Pa_s'] * 1e4:>13.3f} ± {row['eta_error_Pa_s'] * 1e4:<6.3f}{row['eta_vs_target']:>+10.1%}"
                     f"  {row['eta_method']}, {row['temperature_K']:.1f} K")
    return lines


def measure_scene_transport(scene, fluid="mpc", frames=3000, frame_interval=None, equilibration=1000, max_lag_ps=None,
                            n_blocks=5, forcing_collisions=2000, out=None, beside=None):
    """Measure D and η of one fluid of ``scene``, print the result as JSON and optionally save it.

    Parameters
    ----------
    scene : Scene
    fluid : str
        "lj", "mpc" or "coupled" (default "mpc").
    frames : int
        Frames sampled (default 3000).
    frame_interval : int or None
        MD steps between frames; None (default): the collision interval for ``mpc`` (the velocity is
        constant between collisions, so the VACF's trapezoid over collision times is exact; at 20 steps
        with 28-step collisions the VACF's D came out 11% above the MSD's, docs/validation.md §3d), 20
        otherwise.
    equilibration : int
        MD steps before sampling (default 1000).
    max_lag_ps : float or None
        Green-Kubo integration limit, ps; None (default): a fifth of a block.
    n_blocks : int
        Blocks of the error estimates (default 5).
    forcing_collisions : int
        MPC only: collisions of the periodic-forcing measurement of η, added as
        ``periodic_forcing`` and used in the Yeh–Hummer correction (default 2000; 0 skips it).
    out : str or None
        JSON file to write the result to (default None: print only).
    beside : str or None
        A result JSON of an earlier run (of the other fluid, say): its measured D and η are printed
        in a table beside this run's, on standard error (default None: this run's row only).

    Returns
    -------
    dict
        The result of :func:`openmm_mpc.transport.campaigns.measure.measure_transport`, with
        ``periodic_forcing`` when measured and ``measured`` (:func:`measured_summary`).
    """
    if frame_interval is None:
        frame_interval = scene.collision.collision_interval if fluid == "mpc" else 20
    check_transport_options(frames, frame_interval, equilibration, max_lag_ps, n_blocks, forcing_collisions)
    earlier = []
    if beside is not None:
        with open(beside) as stream:
            data = json.load(stream)
        if "D_corrected_nm2_per_ps" not in data:
            raise ValueError(f"beside: {beside} is not a result of `transport` (no D_corrected_nm2_per_ps)")
        earlier = [measured_summary(data)]
    # MPC: the periodic-forcing η is the precise one (the transverse-current estimate scatters far
    # more, docs/validation.md §1c) and is the one in the Yeh–Hummer correction.
    result = measure_transport(scene, fluid, frames=frames, frame_interval=frame_interval,
                               equilibration=equilibration, max_lag_ps=max_lag_ps, n_blocks=n_blocks,
                               forcing_collisions=forcing_collisions)
    result["measured"] = measured_summary(result)
    print(json.dumps(result, indent=2))
    print("\n".join(summary_lines(earlier + [result["measured"]])), file=sys.stderr)
    if out:
        write_json(out, result)
    return result
