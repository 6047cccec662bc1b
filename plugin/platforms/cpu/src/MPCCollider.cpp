#include "MPCCollider.h"
#include "openmm/OpenMMException.h"

using namespace OpenMMMPC;

// The work is organised in passes over the particles in index order, with all random access going
// to per-cell arrays (small enough to stay in cache), so no particle data is gathered by cell.
// Per-cell sums run over the particles in increasing index order, as NumPy's bincount does, so the
// sums round identically. With threads, each thread owns a range of cells for the sums (and visits
// the particles in them in index order), and a range of particles for the per-particle updates:
// the result does not depend on the number of threads.
CollisionStats MPCCollider::collide(const CollisionParams& params, int n, const double* positions, double* velocities,
                                    const double* masses, const double* weights, const double box[3],
                                    long long collisionIndex, Workers* pool) {
    if (!params.useGeometry && weights == nullptr)
        throw OpenMM::OpenMMException("MPCCollisionForce: per-particle mode needs particle weights");
    if (params.thermostatOnly && !(params.thermostat && (params.thermostatBufferCells || params.thermostatAtomisticCells)))
        throw OpenMM::OpenMMException("MPCCollisionForce: a thermostat pass needs the thermostat with buffer or atomistic cells");
    const Grid grid = makeGrid(params, box, collisionIndex);
    const Particles particles = {n, positions, velocities, masses, weights};
    binParticles(grid, particles, pool);
    sumCells(params, grid, particles, pool);
    const CollisionStats stats = chooseCells(params, grid, pool);
    if (params.thermostat) {
        rotatedKineticEnergies(params, grid, particles, pool);
        thermostatScales(params, grid, pool);
    }
    updateVelocities(params, particles, pool);
    return stats;
}
