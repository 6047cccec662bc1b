#ifndef OPENMM_MPC_COLLISION_H_
#define OPENMM_MPC_COLLISION_H_

// One SRD collision (random axis), the C++ port of openmm_mpc/reference/collision.py:collide().

#include "SlabWeight.h"
#include <cstdint>
#include <vector>

namespace OpenMM {
class ThreadPool;
}

namespace OpenMMMPC {

struct CollisionParams {
    double cellSize = 1.0;
    double rotationAngle = 0.0;
    uint64_t seed = 0;
    bool useGeometry = true;          ///< w_cm = w(x_cm); else the mass-weighted mean of per-particle weights
    SlabGeometryParams geometry;      ///< default: zero widths, w = 0 everywhere (pure MPC)
    bool thermostat = false;
    double kT = 0.0;                  ///< kJ/mol
    bool thermostatBufferCells = false; ///< also rescale (unrotated) the non-colliding cells with 0 < P < 1
    bool thermostatAtomisticCells = false; ///< also rescale (unrotated) the cells with P = 0 (the LJ region)
    /// A thermostat pass between collisions: nothing rotates; only the cells the two flags above name
    /// are rescaled (cells with P = 1 are left alone); grid shift and Gamma draws from
    /// DOMAIN_THERMOSTAT_PASS keyed on the MD step passed as the collision index.
    bool thermostatOnly = false;
};

struct CollisionStats {
    long long occupiedCells = 0;
    long long candidateCells = 0;
    long long collidedCells = 0;
    long long collidedParticles = 0;
};

/**
 * Performs collisions on flat arrays: positions and velocities are 3n doubles (x0 y0 z0 x1 ...),
 * masses and (in per-particle mode) weights n doubles. Velocities are overwritten. The result
 * does not depend on the number of threads. Scratch memory is kept between calls.
 */
class MPCCollider {
public:
    CollisionStats collide(const CollisionParams& params, int numParticles, const double* positions, double* velocities,
                           const double* masses, const double* weights, const double boxLengths[3],
                           long long collisionIndex, OpenMM::ThreadPool* pool);
private:
    struct CellSums {
        long long count = 0;
        double mass = 0.0, weighted = 0.0, momentum[3] = {0.0, 0.0, 0.0};
    };
    struct CellRotation {
        double vcm[3], axis[3], scale; // scale == +0.0: the cell's velocities do not change
        bool rotate;                   // false: a buffer cell that is only thermostatted
    };
    std::vector<uint32_t> cellOfParticle;
    std::vector<double> shiftedX, kinetic, rotated;
    std::vector<CellSums> sums;
    std::vector<CellRotation> rotations;
    std::vector<std::vector<int> > ownerLists; ///< [chunk * T + owner]: particles of a chunk in the owner's cells
};

/** The grid shift of collision ``collisionIndex``: uniform in [0, a)^3, nm. */
void gridShift(uint64_t seed, long long collisionIndex, double cellSize, double shift[3]);

/** Gamma(shape, 1) by Marsaglia-Tsang in rounds, exactly as philox.gamma_variates for one index. */
double gammaVariate(uint64_t seed, uint32_t index, uint32_t step, uint32_t domain, double shape, int firstPurpose = 1,
                    int maxRounds = 64);

} // namespace OpenMMMPC

#endif
