// The cell grid of a collision: its random shift, the cell of each particle, and the per-cell sums.

#include "CollisionPasses.h"
#include "MPCCollider.h"
#include "Philox.h"
#include "openmm/OpenMMException.h"
#include <atomic>
#include <cmath>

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

} // namespace

void OpenMMMPC::gridShift(uint64_t seed, long long collisionIndex, double cellSize, double shift[3]) {
    double u[4];
    philoxUniforms(seed, GLOBAL_INDEX, (uint32_t) collisionIndex, 0, DOMAIN_GRID_SHIFT, u);
    for (int k = 0; k < 3; k++)
        shift[k] = u[k] * cellSize;
}

MPCCollider::Grid MPCCollider::makeGrid(const CollisionParams& params, const double box[3], long long collisionIndex) {
    Grid grid;
    const double a = grid.cellSize = params.cellSize;
    if (!(a > 0.0))
        throw OpenMM::OpenMMException("MPCCollisionForce: cellSize must be > 0");
    if (params.thermostatOnly) { // a pass draws its shift from its own domain, so it never repeats a collision's grid
        double u[4];
        philoxUniforms(params.seed, GLOBAL_INDEX, (uint32_t) collisionIndex, 0, DOMAIN_THERMOSTAT_PASS, u);
        for (int k = 0; k < 3; k++)
            grid.shift[k] = u[k] * a;
    }
    else
        gridShift(params.seed, collisionIndex, a, grid.shift);
    for (int k = 0; k < 3; k++) {
        grid.box[k] = box[k];
        grid.cells[k] = (int64_t) std::nearbyint(box[k] / a);
        if (grid.cells[k] < 1)
            throw OpenMM::OpenMMException("MPCCollisionForce: the periodic box must hold at least one cell along each axis");
    }
    grid.numCells = grid.cells[0] * grid.cells[1] * grid.cells[2];
    if (grid.numCells >= (int64_t) 0xFFFFFFFFu)
        throw OpenMM::OpenMMException("MPCCollisionForce: more than 2^32 - 2 cells");
    grid.step = (uint32_t) collisionIndex;
    return grid;
}

// The cell of each particle on the shifted grid, and its wrapped position on the shifted grid. With T threads, each chunk of the
// index range also sorts its particles by the thread that owns their cell (in index order), so that
// every owner visits its particles in increasing index order: chunk 0's, then chunk 1's, ...
void MPCCollider::binParticles(const Grid& grid, const Particles& particles, Workers* pool) {
    const int n = particles.n;
    const double a = grid.cellSize;
    std::atomic<bool> nonFinite(false);
    auto cellOf = [&](int i, double* wrapped) -> uint32_t {
        int64_t index[3];
        for (int k = 0; k < 3; k++) {
            double s = numpyMod(particles.positions[3 * i + k] + grid.shift[k], grid.box[k]);
            if (!(s >= 0.0 && s <= grid.box[k])) { // NaN or infinite position
                nonFinite = true;
                s = 0.0;
            }
            wrapped[k] = s;
            index[k] = std::min((int64_t) (s / a), grid.cells[k] - 1);
        }
        return (uint32_t) (index[0] + grid.cells[0] * (index[1] + grid.cells[1] * index[2]));
    };
    cellOfParticle.resize(n);
    shifted.resize(3 * (size_t) n);
    const int maxThreads = threadCount(pool);
    if ((int) ownerLists.size() < maxThreads * maxThreads)
        ownerLists.resize(maxThreads * maxThreads);
    parallel(pool, [&](int thread, int numThreads) {
        int begin, end;
        threadRange(n, thread, numThreads, begin, end);
        if (numThreads == 1) {
            for (int i = begin; i < end; i++)
                cellOfParticle[i] = cellOf(i, &shifted[3 * (size_t) i]);
            return;
        }
        std::vector<int>* lists = &ownerLists[thread * numThreads];
        std::vector<int64_t> ownedFrom(numThreads + 1); // thread t owns the cells [ownedFrom[t], ownedFrom[t + 1])
        for (int t = 0; t < numThreads; t++) {
            lists[t].clear();
            int64_t last;
            threadRange(grid.numCells, t, numThreads, ownedFrom[t], last);
            ownedFrom[t + 1] = last;
        }
        for (int i = begin; i < end; i++) {
            const uint32_t c = cellOf(i, &shifted[3 * (size_t) i]);
            cellOfParticle[i] = c;
            int owner = 0; // a few comparisons, not a 64-bit division per particle
            while ((int64_t) c >= ownedFrom[owner + 1])
                owner++;
            lists[owner].push_back(i);
        }
    });
    if (nonFinite)
        throw OpenMM::OpenMMException("MPCCollisionForce: a particle position is not finite");
}

// Per cell: particle count, mass, the mass-weighted sum of x (a region; of y and z too for a sphere) or of w, momentum.
void MPCCollider::sumCells(const CollisionParams& params, const Grid& grid, const Particles& particles,
                           Workers* pool) {
    sums.assign(grid.numCells, CellSums());
    const bool geometry = params.useGeometry;
    const bool sphere = geometry && params.geometry.sphere;
    const double* masses = particles.masses;
    const double* velocities = particles.velocities;
    auto accumulate = [&](int i) {
        CellSums& cs = sums[cellOfParticle[i]];
        const double m = masses[i];
        cs.count++;
        cs.mass += m;
        const double* wrapped = &shifted[3 * (size_t) i];
        cs.weighted += m * (geometry ? wrapped[0] : particles.weights[i]);
        if (sphere)
            for (int k = 0; k < 2; k++)
                cs.weightedYZ[k] += m * wrapped[k + 1];
        for (int k = 0; k < 3; k++)
            cs.momentum[k] += m * velocities[3 * i + k];
    };
    parallel(pool, [&](int thread, int numThreads) { forEachOwned(ownerLists, particles.n, thread, numThreads, accumulate); });
}
