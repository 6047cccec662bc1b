#ifndef OPENMM_MPC_COLLISION_PARAMS_H_
#define OPENMM_MPC_COLLISION_PARAMS_H_

// The parameters of one collision as a kernel sees them (MPCCollisionForce::collisionParams).

#include "internal/RegionWeight.h"
#include <cstdint>
#include <vector>

namespace OpenMMMPC {

struct CollisionParams {
    double cellSize = 1.0;
    double rotationAngle = 0.0;
    uint64_t seed = 0;
    bool useGeometry = true;          ///< w_cm = w(r_cm); else the mass-weighted mean of per-particle weights
    RegionGeometry geometry;          ///< default: a slab of zero widths, w = 0 everywhere (pure MPC)
    bool thermostat = false;
    double kT = 0.0;                  ///< kJ/mol
    bool thermostatBufferCells = false; ///< also rescale (unrotated) the non-colliding cells with 0 < P < 1
    bool thermostatAtomisticCells = false; ///< also rescale (unrotated) the cells with P = 0 (the LJ region)
    /// A thermostat pass between collisions: nothing rotates; only the cells the two flags above name
    /// are rescaled (cells with P = 1 are left alone); grid shift and Gamma draws from
    /// DOMAIN_THERMOSTAT_PASS keyed on the MD step passed as the collision index.
    bool thermostatOnly = false;
};

/** What one collision did (a kernel's answer, whichever platform ran it). */
struct CollisionStats {
    long long occupiedCells = 0;
    long long candidateCells = 0;
    long long collidedCells = 0;
    long long collidedParticles = 0;
};

/**
 * An on/off option of the collision rule: its name, which is the key of the Python part's flag
 * under [collision] in a scene's TOML (e.g. "thermostat.buffer_cells"), and the parameter it sets.
 * MPCCollisionForce::setOption, the XML proxy and the Python factory all go through this table,
 * so a new option is one row here and the code that uses it.
 */
struct CollisionOption {
    const char* name;
    bool CollisionParams::*member;
};

inline const std::vector<CollisionOption>& collisionOptions() {
    static const std::vector<CollisionOption> options = {
        {"thermostat.buffer_cells", &CollisionParams::thermostatBufferCells},
        {"thermostat.atomistic_cells", &CollisionParams::thermostatAtomisticCells},
    };
    return options;
}

} // namespace OpenMMMPC

#endif
