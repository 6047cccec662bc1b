#ifndef OPENMM_MPC_COLLIDER_H_
#define OPENMM_MPC_COLLIDER_H_

// One SRD collision (random axis) on the CPU, the C++ port of openmm_mpc/reference/collision.py:collide().
// The passes live in src/CollisionCells.cpp (grid, binning, per-cell sums), src/CollisionRotation.cpp
// (which cells collide, their axes, the new velocities) and src/CollisionThermostat.cpp (MBS rescaling).

#include "internal/CollisionParams.h"
#include <cstdint>
#include <vector>

namespace OpenMMMPC {

class Workers;

/**
 * Performs collisions on flat arrays: positions and velocities are 3n doubles (x0 y0 z0 x1 ...),
 * masses and (in per-particle mode) weights n doubles. Velocities are overwritten. The result
 * does not depend on the number of threads. Scratch memory is kept between calls.
 */
class MPCCollider {
public:
    CollisionStats collide(const CollisionParams& params, int numParticles, const double* positions, double* velocities,
                           const double* masses, const double* weights, const double boxLengths[3],
                           long long collisionIndex, Workers* pool);
private:
    /** The randomly shifted cell grid of one collision or thermostat pass. */
    struct Grid {
        double cellSize, shift[3], box[3];
        int64_t cells[3], numCells;
        uint32_t step; ///< the Philox step counter: the collision index, or the MD step of a pass
    };
    /** The caller's arrays for one call. */
    struct Particles {
        int n;
        const double* positions;
        double* velocities;
        const double* masses;
        const double* weights; ///< per-particle mode only
    };
    struct CellSums {
        long long count = 0;
        double mass = 0.0, weighted = 0.0, momentum[3] = {0.0, 0.0, 0.0};
        double weightedYZ[2] = {0.0, 0.0}; ///< a sphere: the mass-weighted sums of y and z
    };
    struct CellRotation {
        double vcm[3], axis[3], scale; // scale == +0.0: the cell's velocities do not change
        bool rotate;                   // false: a buffer cell that is only thermostatted
    };

    // CollisionCells.cpp
    static Grid makeGrid(const CollisionParams& params, const double box[3], long long collisionIndex);
    void binParticles(const Grid& grid, const Particles& particles, Workers* pool);
    void sumCells(const CollisionParams& params, const Grid& grid, const Particles& particles, Workers* pool);
    // CollisionRotation.cpp
    CollisionStats chooseCells(const CollisionParams& params, const Grid& grid, Workers* pool);
    void decideCell(const CollisionParams& params, const Grid& grid, int64_t cell, CollisionStats& stats);
    void updateVelocities(const CollisionParams& params, const Particles& particles, Workers* pool);
    // CollisionThermostat.cpp
    void rotatedKineticEnergies(const CollisionParams& params, const Grid& grid, const Particles& particles,
                                Workers* pool);
    void thermostatScales(const CollisionParams& params, const Grid& grid, Workers* pool);

    std::vector<uint32_t> cellOfParticle;
    std::vector<double> shifted, kinetic, rotated; ///< shifted: each particle's wrapped x y z on the shifted grid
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
