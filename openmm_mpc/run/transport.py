"""Measuring the transport coefficients of a scene's fluid by simulation, and reporting them.

:func:`measure_scene_transport` is what ``python -m openmm_mpc transport`` does.
"""

import json

from openmm_mpc._units import require_int
from openmm_mpc.run.output import write_json
from openmm_mpc.transport.campaigns.measure import measure_transport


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


def measure_scene_transport(scene, fluid="mpc", frames=3000, frame_interval=20, equilibration=1000, max_lag_ps=None,
                            n_blocks=5, forcing_collisions=2000, out=None):
    """Measure D and η of one fluid of ``scene``, print the result as JSON and optionally save it.

    Parameters
    ----------
    scene : Scene
    fluid : str
        "lj", "mpc" or "coupled" (default "mpc").
    frames : int
        Frames sampled (default 3000).
    frame_interval : int
        MD steps between frames (default 20).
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

    Returns
    -------
    dict
        The result of :func:`openmm_mpc.transport.campaigns.measure.measure_transport`, with
        ``periodic_forcing`` when measured.
    """
    check_transport_options(frames, frame_interval, equilibration, max_lag_ps, n_blocks, forcing_collisions)
    # MPC: the periodic-forcing η is the precise one (the transverse-current estimate scatters far
    # more, docs/validation.md §1c) and is the one in the Yeh–Hummer correction.
    result = measure_transport(scene, fluid, frames=frames, frame_interval=frame_interval,
                               equilibration=equilibration, max_lag_ps=max_lag_ps, n_blocks=n_blocks,
                               forcing_collisions=forcing_collisions)
    print(json.dumps(result, indent=2))
    if out:
        write_json(out, result)
    return result
