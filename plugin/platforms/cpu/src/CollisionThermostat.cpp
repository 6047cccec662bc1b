// The MBS cell thermostat: each thermostatted cell's relative velocities (rotated where the cell
// collides) are rescaled so that their kinetic energy becomes a Gamma(3 (N_c - 1) / 2, kT) draw.

#include "CollisionPasses.h"
#include "MPCCollider.h"
#include "Philox.h"
#include "openmm/OpenMMException.h"
#include <cmath>
#include <string>

using namespace OpenMMMPC;

double OpenMMMPC::gammaVariate(uint64_t seed, uint32_t index, uint32_t step, uint32_t domain, double shape,
                               int firstPurpose, int maxRounds) {
    if (shape < 1.0)
        throw OpenMM::OpenMMException("gammaVariate: Marsaglia-Tsang without boosting needs shape >= 1");
    const double d = shape - 1.0 / 3.0;
    const double c = 1.0 / std::sqrt(9.0 * d);
    for (int round = 0; round < maxRounds; round++) {
        double u[4];
        philoxUniforms(seed, index, step, (uint32_t) (firstPurpose + round), domain, u);
        double normal = std::sqrt(-2.0 * std::log(u[0])) * std::cos((2.0 * M_PI) * u[1]);
        double v = std::pow(1.0 + c * normal, 3.0);
        if (v > 0.0) {
            if (std::log(u[2]) < 0.5 * (normal * normal) + d - d * v + d * std::log(v))
                return d * v;
        }
    }
    throw OpenMM::OpenMMException("gammaVariate: draw not accepted after " + std::to_string(maxRounds) + " rounds");
}

// Per cell (threads own ranges of cells, particles in index order): twice the kinetic energy of the
// relative velocities after the rotation, which are kept for updateVelocities.
void MPCCollider::rotatedKineticEnergies(const CollisionParams& params, const Grid& grid, const Particles& particles,
                                         Workers* pool) {
    const double cosA = std::cos(params.rotationAngle), sinA = std::sin(params.rotationAngle);
    const double* velocities = particles.velocities;
    kinetic.assign(grid.numCells, 0.0);
    rotated.resize(3 * (size_t) particles.n);
    auto kineticOf = [&](int i) {
        const uint32_t c = cellOfParticle[i];
        const CellRotation& rot = rotations[c];
        if (rot.scale == 0.0)
            return;
        const double r[3] = {velocities[3 * i] - rot.vcm[0], velocities[3 * i + 1] - rot.vcm[1],
                             velocities[3 * i + 2] - rot.vcm[2]};
        double* out = &rotated[3 * i];
        if (rot.rotate)
            rotateRelative(r, rot.axis, cosA, sinA, out);
        else
            for (int k = 0; k < 3; k++)
                out[k] = r[k];
        kinetic[c] += particles.masses[i] * (out[0] * out[0] + out[1] * out[1] + out[2] * out[2]);
    };
    parallel(pool, [&](int thread, int numThreads) { forEachOwned(ownerLists, particles.n, thread, numThreads, kineticOf); });
}

// Per cell: the scale factor sqrt(target / kinetic) of the thermostatted cells.
void MPCCollider::thermostatScales(const CollisionParams& params, const Grid& grid, Workers* pool) {
    const uint32_t domain = params.thermostatOnly ? DOMAIN_THERMOSTAT_PASS : DOMAIN_COLLISION;
    parallel(pool, [&](int thread, int numThreads) {
        int64_t c0, c1;
        threadRange(grid.numCells, thread, numThreads, c0, c1);
        for (int64_t c = c0; c < c1; c++) {
            CellRotation& rot = rotations[c];
            if (rot.scale == 0.0)
                continue;
            const double cellKinetic = 0.5 * kinetic[c];
            const double shape = 1.5 * (double) (sums[c].count - 1);
            const double target = params.kT * gammaVariate(params.seed, (uint32_t) c, grid.step, domain, shape);
            rot.scale = cellKinetic > 0.0 ? std::sqrt(target / cellKinetic) : 1.0;
            if (rot.scale == 0.0)
                rot.scale = -0.0; // a zero target: still a colliding cell (the flag is scale != +0.0 bitwise)
        }
    });
}
