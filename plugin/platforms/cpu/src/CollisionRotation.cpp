// Which cells collide (probability P = 1 - w of the cell, a Philox draw), their random axes, and the
// new velocities: v = v_cm + R(alpha) (v - v_cm), times the thermostat's scale factor where it acts.

#include "CollisionPasses.h"
#include "MPCCollider.h"
#include "Philox.h"
#include <cmath>

using namespace OpenMMMPC;

namespace {

/** A uniformly random unit vector from two uniforms, as reference/collision.py draws the axis. */
inline void randomAxis(const double u[4], double axis[3]) {
    const double cosTheta = 2.0 * u[0] - 1.0;
    const double sinTheta = std::sqrt(std::max(0.0, 1.0 - cosTheta * cosTheta));
    const double phi = (2.0 * M_PI) * u[1];
    axis[0] = sinTheta * std::cos(phi);
    axis[1] = sinTheta * std::sin(phi);
    axis[2] = cosTheta;
}

} // namespace

// Per cell (threads own ranges of cells): whether it collides, is only rescaled, or is left alone.
CollisionStats MPCCollider::chooseCells(const CollisionParams& params, const Grid& grid, Workers* pool) {
    rotations.resize(grid.numCells);
    std::vector<CollisionStats> threadStats(threadCount(pool));
    parallel(pool, [&](int thread, int numThreads) {
        int64_t c0, c1;
        threadRange(grid.numCells, thread, numThreads, c0, c1);
        for (int64_t c = c0; c < c1; c++)
            decideCell(params, grid, c, threadStats[thread]);
    });
    CollisionStats total;
    for (const CollisionStats& s : threadStats) {
        total.occupiedCells += s.occupiedCells;
        total.candidateCells += s.candidateCells;
        total.collidedCells += s.collidedCells;
        total.collidedParticles += s.collidedParticles;
    }
    return total;
}

void MPCCollider::decideCell(const CollisionParams& params, const Grid& grid, int64_t c, CollisionStats& stats) {
    CellRotation& rot = rotations[c];
    rot.scale = 0.0; // 0: the cell does not collide
    const CellSums& cs = sums[c];
    if (cs.count == 0)
        return;
    stats.occupiedCells++;
    if (cs.count < 2)
        return;
    double cellWeight = cs.weighted / cs.mass;
    if (params.useGeometry) { // w at the centre of mass, back in the unshifted frame
        const double cm[3] = {cs.weighted / cs.mass - grid.shift[0], cs.weightedYZ[0] / cs.mass - grid.shift[1],
                              cs.weightedYZ[1] / cs.mass - grid.shift[2]};
        cellWeight = params.geometry.weight(cm, grid.box);
    }
    const double collisionProbability = 1.0 - cellWeight;
    const bool thermostat = params.thermostat;
    if (params.thermostatOnly) { // rescaled only: the buffer cells and/or the LJ-region cells
        const bool bufferCell = collisionProbability > 0.0 && collisionProbability < 1.0;
        if (!((bufferCell && params.thermostatBufferCells) ||
              (!(collisionProbability > 0.0) && params.thermostatAtomisticCells)))
            return;
        stats.candidateCells++;
        for (int k = 0; k < 3; k++)
            rot.vcm[k] = cs.momentum[k] / cs.mass;
        rot.rotate = false;
        rot.scale = 1.0;
        return;
    }
    // An LJ-region cell (P = 0) is visited only to be thermostatted.
    const bool atomisticThermostat = thermostat && params.thermostatAtomisticCells && !(collisionProbability > 0.0);
    if (!(collisionProbability > 0.0) && !atomisticThermostat)
        return;
    if (collisionProbability > 0.0)
        stats.candidateCells++;
    double u[4];
    philoxUniforms(params.seed, (uint32_t) c, grid.step, 0, DOMAIN_COLLISION, u);
    const bool accepted = u[2] < collisionProbability;
    if (!accepted && !atomisticThermostat && !(thermostat && params.thermostatBufferCells && collisionProbability < 1.0))
        return;
    for (int k = 0; k < 3; k++)
        rot.vcm[k] = cs.momentum[k] / cs.mass;
    rot.rotate = accepted;
    rot.scale = 1.0;
    if (!accepted) // thermostatted only: relative velocities rescaled, not rotated
        return;
    stats.collidedCells++;
    stats.collidedParticles += cs.count;
    randomAxis(u, rot.axis);
}

// Per particle (threads own ranges of particles): the members of colliding cells get their new velocity.
void MPCCollider::updateVelocities(const CollisionParams& params, const Particles& particles, Workers* pool) {
    const double cosA = std::cos(params.rotationAngle), sinA = std::sin(params.rotationAngle);
    const bool thermostat = params.thermostat;
    parallel(pool, [&](int thread, int numThreads) {
        int begin, end;
        threadRange(particles.n, thread, numThreads, begin, end);
        for (int i = begin; i < end; i++) {
            const CellRotation& rot = rotations[cellOfParticle[i]];
            if (!std::signbit(rot.scale) && rot.scale == 0.0)
                continue;
            double* v = particles.velocities + 3 * i;
            if (thermostat) {
                const double* out = &rotated[3 * i]; // rotated by rotatedKineticEnergies
                for (int k = 0; k < 3; k++)
                    v[k] = rot.vcm[k] + out[k] * rot.scale;
            }
            else {
                const double r[3] = {v[0] - rot.vcm[0], v[1] - rot.vcm[1], v[2] - rot.vcm[2]};
                double out[3];
                rotateRelative(r, rot.axis, cosA, sinA, out);
                for (int k = 0; k < 3; k++)
                    v[k] = rot.vcm[k] + out[k];
            }
        }
    });
}
