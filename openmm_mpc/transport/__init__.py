"""Transport coefficients: SRD analytic formulas, estimators from trajectories, MPC–LJ matching."""

from openmm_mpc.transport.analytic import SRDTransport, srd_transport
from openmm_mpc.transport.matching import MatchedParameters, MatchingError, match_mpc_to_targets

__all__ = ["SRDTransport", "srd_transport", "MatchedParameters", "MatchingError", "match_mpc_to_targets"]
