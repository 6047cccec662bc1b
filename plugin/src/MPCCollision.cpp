#include "MPCCollision.h"
#include "Philox.h"
#include "openmm/OpenMMException.h"
#include "openmm/internal/ThreadPool.h"
#include <algorithm>
#include <atomic>
#include <cmath>
#include <functional>
#include <string>

using namespace OpenMMMPC;

namespace {

/** np.mod (Python-style remainder, sign of the divisor) for doubles. */
inline double numpyMod(double a, double b) {
    // Fast paths (b > 0): fmod(a, b) = a exactly when |a| < b, and NumPy then adds b to a negative a.
    if (b > 0.0) {
        if (a >= 0.0 && a < b)
            return a == 0.0 ? 0.0 : a;
        if (a < 0.0 && a > -b)
            return a + b;
        if (a >= b && a < 2.0 * b)
            return a - b; // = fmod(a, b) exactly (Sterbenz), positive or +0
    }
    double mod = std::fmod(a, b);
    if (mod != 0.0) {
        if ((b < 0) != (mod < 0))
            mod += b;
    }
    else
        mod = std::copysign(0.0, b);
    return mod;
}

/** Run f(threadIndex, numThreads) on every thread of the pool, or inline without one. */
void parallel(OpenMM::ThreadPool* pool, const std::function<void(int, int)>& f) {
    if (pool == nullptr || pool->getNumThreads() <= 1) {
        f(0, 1);
        return;
    }
    int n = pool->getNumThreads();
    pool->execute([&](OpenMM::ThreadPool&, int thread) { f(thread, n); });
    pool->waitForThreads();
}

} // namespace

void OpenMMMPC::gridShift(uint64_t seed, long long collisionIndex, double cellSize, double shift[3]) {
    double u[4];
    philoxUniforms(seed, GLOBAL_INDEX, (uint32_t) collisionIndex, 0, DOMAIN_GRID_SHIFT, u);
    for (int k = 0; k < 3; k++)
        shift[k] = u[k] * cellSize;
}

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

namespace {

/** Rodrigues rotation of r about the unit axis, written like reference/collision.py:rotate. */
inline void rotateRelative(const double r[3], const double axis[3], double cosA, double sinA, double out[3]) {
    const double along = r[0] * axis[0] + r[1] * axis[1] + r[2] * axis[2];
    const double cross[3] = {axis[1] * r[2] - axis[2] * r[1], axis[2] * r[0] - axis[0] * r[2], axis[0] * r[1] - axis[1] * r[0]};
    const double alongFactor = (1.0 - cosA) * along;
    for (int k = 0; k < 3; k++)
        out[k] = cosA * r[k] + sinA * cross[k] + alongFactor * axis[k];
}

} // namespace

// The work is organised in passes over the particles in index order, with all random access going
// to per-cell arrays (small enough to stay in cache), so no particle data is gathered by cell.
// Per-cell sums run over the particles in increasing index order, as NumPy's bincount does, so the
// sums round identically. With threads, each thread owns a range of cells for the sums (and visits
// the particles in them in index order), and a range of particles for the per-particle updates:
// the result does not depend on the number of threads.
CollisionStats MPCCollider::collide(const CollisionParams& params, int n, const double* positions, double* velocities,
                                    const double* masses, const double* weights, const double box[3],
                                    long long collisionIndex, OpenMM::ThreadPool* pool) {
    const double a = params.cellSize;
    if (!(a > 0.0))
        throw OpenMM::OpenMMException("MPCCollisionForce: cellSize must be > 0");
    if (!params.useGeometry && weights == nullptr)
        throw OpenMM::OpenMMException("MPCCollisionForce: per-particle mode needs particle weights");
    if (params.thermostatOnly && !(params.thermostat && (params.thermostatBufferCells || params.thermostatAtomisticCells)))
        throw OpenMM::OpenMMException("MPCCollisionForce: a thermostat pass needs the thermostat with buffer or atomistic cells");
    double shift[3];
    if (params.thermostatOnly) {
        double u[4];
        philoxUniforms(params.seed, GLOBAL_INDEX, (uint32_t) collisionIndex, 0, DOMAIN_THERMOSTAT_PASS, u);
        for (int k = 0; k < 3; k++)
            shift[k] = u[k] * a;
    }
    else
        gridShift(params.seed, collisionIndex, a, shift);
    int64_t cells[3];
    for (int k = 0; k < 3; k++) {
        cells[k] = (int64_t) std::nearbyint(box[k] / a);
        if (cells[k] < 1)
            throw OpenMM::OpenMMException("MPCCollisionForce: the periodic box must hold at least one cell along each axis");
    }
    const int64_t numCells = cells[0] * cells[1] * cells[2];
    if (numCells >= (int64_t) 0xFFFFFFFFu)
        throw OpenMM::OpenMMException("MPCCollisionForce: more than 2^32 - 2 cells");
    const uint32_t step = (uint32_t) collisionIndex;
    const bool geometry = params.useGeometry, thermostat = params.thermostat;
    const int maxThreads = (pool == nullptr ? 1 : std::max(1, pool->getNumThreads()));

    // Pass 1 (particles): cell of each particle on the shifted grid (and its shifted x).
    // Pass 2 (cells owned by threads, particles scanned in order): counts, mass, x or w sums, momentum.
    std::atomic<bool> nonFinite(false);
    auto cellOf = [&](int i, double& x) -> uint32_t {
        int64_t index[3];
        for (int k = 0; k < 3; k++) {
            double s = numpyMod(positions[3 * i + k] + shift[k], box[k]);
            if (!(s >= 0.0 && s <= box[k])) { // NaN or infinite position
                nonFinite = true;
                s = 0.0;
            }
            if (k == 0)
                x = s;
            index[k] = std::min((int64_t) (s / a), cells[k] - 1);
        }
        return (uint32_t) (index[0] + cells[0] * (index[1] + cells[1] * index[2]));
    };
    auto accumulate = [&](CellSums& cs, int i, double x) {
        const double m = masses[i];
        cs.count++;
        cs.mass += m;
        cs.weighted += m * (geometry ? x : weights[i]);
        for (int k = 0; k < 3; k++)
            cs.momentum[k] += m * velocities[3 * i + k];
    };
    cellOfParticle.resize(n);
    shiftedX.resize(n);
    sums.assign(numCells, CellSums());
    // With T threads, thread t owns the cells [numCells t / T, numCells (t + 1) / T). Pass 1 sorts each
    // chunk's particles by owner (in index order), so that every owner visits its particles in
    // increasing index order: chunk 0's, then chunk 1's, ...
    const int numLists = maxThreads * maxThreads;
    if ((int) ownerLists.size() < numLists)
        ownerLists.resize(numLists);
    parallel(pool, [&](int thread, int numThreads) {
        int begin = (int) ((long long) n * thread / numThreads), end = (int) ((long long) n * (thread + 1) / numThreads);
        if (numThreads == 1) {
            for (int i = begin; i < end; i++)
                cellOfParticle[i] = cellOf(i, shiftedX[i]);
            return;
        }
        std::vector<int>* lists = &ownerLists[thread * numThreads];
        for (int t = 0; t < numThreads; t++)
            lists[t].clear();
        for (int i = begin; i < end; i++) {
            const uint32_t c = cellOf(i, shiftedX[i]);
            cellOfParticle[i] = c;
            lists[(int) ((((int64_t) c + 1) * numThreads - 1) / numCells)].push_back(i);
        }
    });
    if (nonFinite)
        throw OpenMM::OpenMMException("MPCCollisionForce: a particle position is not finite");
    // forEachOwned(thread, numThreads, f): f(i) for the particles in the thread's cells, in index order
    auto forEachOwned = [&](int thread, int numThreads, auto&& f) { // generic: f is inlined, no std::function per particle
        if (numThreads == 1) {
            for (int i = 0; i < n; i++)
                f(i);
            return;
        }
        for (int chunk = 0; chunk < numThreads; chunk++)
            for (int i : ownerLists[chunk * numThreads + thread])
                f(i);
    };
    parallel(pool, [&](int thread, int numThreads) {
        if (numThreads == 1) {
            for (int i = 0; i < n; i++)
                accumulate(sums[cellOfParticle[i]], i, shiftedX[i]);
            return;
        }
        forEachOwned(thread, numThreads, [&](int i) { accumulate(sums[cellOfParticle[i]], i, shiftedX[i]); });
    });

    // Pass 3 (cells): probability, acceptance, axis and centre-of-mass velocity of colliding cells.
    const double cosA = std::cos(params.rotationAngle), sinA = std::sin(params.rotationAngle);
    rotations.resize(numCells);
    std::vector<CollisionStats> threadStats(maxThreads);
    parallel(pool, [&](int thread, int numThreads) {
        CollisionStats& stats = threadStats[thread];
        const int64_t c0 = numCells * thread / numThreads, c1 = numCells * (thread + 1) / numThreads;
        for (int64_t c = c0; c < c1; c++) {
            CellRotation& rot = rotations[c];
            rot.scale = 0.0; // 0: the cell does not collide
            const CellSums& cs = sums[c];
            if (cs.count == 0)
                continue;
            stats.occupiedCells++;
            if (cs.count < 2)
                continue;
            const double cellWeight = geometry ? params.geometry.weight(cs.weighted / cs.mass - shift[0], box[0])
                                               : cs.weighted / cs.mass;
            const double probability = 1.0 - cellWeight;
            if (params.thermostatOnly) { // rescaled only: the buffer cells and/or the LJ-region cells
                const bool bufferCell = probability > 0.0 && probability < 1.0;
                if (!((bufferCell && params.thermostatBufferCells) || (!(probability > 0.0) && params.thermostatAtomisticCells)))
                    continue;
                stats.candidateCells++;
                for (int k = 0; k < 3; k++)
                    rot.vcm[k] = cs.momentum[k] / cs.mass;
                rot.rotate = false;
                rot.scale = 1.0;
                continue;
            }
            // An LJ-region cell (P = 0) is visited only to be thermostatted.
            const bool atomisticThermostat = thermostat && params.thermostatAtomisticCells && !(probability > 0.0);
            if (!(probability > 0.0) && !atomisticThermostat)
                continue;
            if (probability > 0.0)
                stats.candidateCells++;
            double u[4];
            philoxUniforms(params.seed, (uint32_t) c, step, 0, DOMAIN_COLLISION, u);
            const bool accepted = u[2] < probability;
            if (!accepted && !atomisticThermostat && !(thermostat && params.thermostatBufferCells && probability < 1.0))
                continue;
            for (int k = 0; k < 3; k++)
                rot.vcm[k] = cs.momentum[k] / cs.mass;
            rot.rotate = accepted;
            if (!accepted) { // thermostatted only: relative velocities rescaled, not rotated
                rot.scale = 1.0;
                continue;
            }
            stats.collidedCells++;
            stats.collidedParticles += cs.count;
            const double cosTheta = 2.0 * u[0] - 1.0;
            const double sinTheta = std::sqrt(std::max(0.0, 1.0 - cosTheta * cosTheta));
            const double phi = (2.0 * M_PI) * u[1];
            rot.axis[0] = sinTheta * std::cos(phi);
            rot.axis[1] = sinTheta * std::sin(phi);
            rot.axis[2] = cosTheta;
            rot.scale = 1.0;
        }
    });

    if (thermostat) {
        // Pass 4 (cells owned by threads): kinetic energy of the rotated relative velocities.
        kinetic.assign(numCells, 0.0);
        rotated.resize(3 * (size_t) n);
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
            kinetic[c] += masses[i] * (out[0] * out[0] + out[1] * out[1] + out[2] * out[2]);
        };
        parallel(pool, [&](int thread, int numThreads) {
            if (numThreads == 1) {
                for (int i = 0; i < n; i++)
                    kineticOf(i);
                return;
            }
            forEachOwned(thread, numThreads, kineticOf);
        });
        // Pass 5 (cells): the MBS scale factor from a Gamma(3 (N_c - 1) / 2, kT) kinetic energy.
        const uint32_t domain = params.thermostatOnly ? DOMAIN_THERMOSTAT_PASS : DOMAIN_COLLISION;
        parallel(pool, [&](int thread, int numThreads) {
            const int64_t c0 = numCells * thread / numThreads, c1 = numCells * (thread + 1) / numThreads;
            for (int64_t c = c0; c < c1; c++) {
                CellRotation& rot = rotations[c];
                if (rot.scale == 0.0)
                    continue;
                const double cellKinetic = 0.5 * kinetic[c];
                const double shape = 1.5 * (double) (sums[c].count - 1);
                const double target = params.kT * gammaVariate(params.seed, (uint32_t) c, step, domain, shape);
                rot.scale = cellKinetic > 0.0 ? std::sqrt(target / cellKinetic) : 1.0;
                if (rot.scale == 0.0)
                    rot.scale = -0.0; // a zero target: still a colliding cell (the flag is scale != +0.0 bitwise)
            }
        });
    }

    // Pass 6 (particles): new velocities of the members of colliding cells.
    parallel(pool, [&](int thread, int numThreads) {
        int begin = (int) ((long long) n * thread / numThreads), end = (int) ((long long) n * (thread + 1) / numThreads);
        for (int i = begin; i < end; i++) {
            const CellRotation& rot = rotations[cellOfParticle[i]];
            if (!std::signbit(rot.scale) && rot.scale == 0.0)
                continue;
            double* v = velocities + 3 * i;
            if (thermostat) {
                const double* out = &rotated[3 * i]; // rotated in pass 4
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

    CollisionStats total;
    for (const CollisionStats& s : threadStats) {
        total.occupiedCells += s.occupiedCells;
        total.candidateCells += s.candidateCells;
        total.collidedCells += s.collidedCells;
        total.collidedParticles += s.collidedParticles;
    }
    return total;
}
