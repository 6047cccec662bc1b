#include "MPCCollision.h"
#include "Philox.h"
#include "openmm/OpenMMException.h"
#include "openmm/internal/ThreadPool.h"
#include <algorithm>
#include <cmath>
#include <functional>
#include <string>

using namespace OpenMMMPC;

namespace {

/** np.mod (Python-style remainder, sign of the divisor) for doubles. */
inline double numpyMod(double a, double b) {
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

CollisionStats MPCCollider::collide(const CollisionParams& params, int n, const double* positions, double* velocities,
                                    const double* masses, const double* weights, const double box[3],
                                    long long collisionIndex, OpenMM::ThreadPool* pool) {
    const double a = params.cellSize;
    if (!(a > 0.0))
        throw OpenMM::OpenMMException("MPCCollisionForce: cellSize must be > 0");
    if (!params.useGeometry && weights == nullptr)
        throw OpenMM::OpenMMException("MPCCollisionForce: per-particle mode needs particle weights");
    double shift[3];
    gridShift(params.seed, collisionIndex, a, shift);
    int64_t cells[3];
    for (int k = 0; k < 3; k++) {
        cells[k] = (int64_t) std::nearbyint(box[k] / a);
        if (cells[k] < 1)
            throw OpenMM::OpenMMException("MPCCollisionForce: the periodic box must hold at least one cell along each axis");
    }
    const int64_t numCells = cells[0] * cells[1] * cells[2];
    if (numCells > (int64_t) 0xFFFFFFFFu)
        throw OpenMM::OpenMMException("MPCCollisionForce: more than 2^32 - 1 cells");
    const uint32_t step = (uint32_t) collisionIndex;

    // Cell of each particle on the shifted grid.
    cellOfParticle.resize(n);
    shiftedX.resize(n);
    parallel(pool, [&](int thread, int numThreads) {
        int begin = (int) ((long long) n * thread / numThreads), end = (int) ((long long) n * (thread + 1) / numThreads);
        for (int i = begin; i < end; i++) {
            int64_t index[3];
            for (int k = 0; k < 3; k++) {
                double s = numpyMod(positions[3 * i + k] + shift[k], box[k]);
                if (k == 0)
                    shiftedX[i] = s;
                index[k] = std::min((int64_t) (s / a), cells[k] - 1);
            }
            cellOfParticle[i] = index[0] + cells[0] * (index[1] + cells[1] * index[2]);
        }
    });

    // Stable counting sort: members of each cell in increasing particle order (NumPy's bincount order).
    cellStart.assign(numCells + 1, 0);
    for (int i = 0; i < n; i++)
        cellStart[cellOfParticle[i] + 1]++;
    for (int64_t c = 0; c < numCells; c++)
        cellStart[c + 1] += cellStart[c];
    order.resize(n);
    {
        std::vector<int64_t> next(cellStart.begin(), cellStart.end() - 1);
        for (int i = 0; i < n; i++)
            order[next[cellOfParticle[i]]++] = i;
    }

    const double cosA = std::cos(params.rotationAngle), sinA = std::sin(params.rotationAngle);
    const int maxThreads = (pool == nullptr ? 1 : std::max(1, pool->getNumThreads()));
    std::vector<CollisionStats> threadStats(maxThreads);
    parallel(pool, [&](int thread, int numThreads) {
        CollisionStats& stats = threadStats[thread];
        std::vector<double> relative;
        int64_t begin = numCells * thread / numThreads, end = numCells * (thread + 1) / numThreads;
        for (int64_t c = begin; c < end; c++) {
            const int64_t first = cellStart[c], count = cellStart[c + 1] - first;
            if (count == 0)
                continue;
            stats.occupiedCells++;
            if (count < 2)
                continue;
            const int* members = &order[first];
            double cellMass = 0.0;
            for (int64_t j = 0; j < count; j++)
                cellMass += masses[members[j]];
            double cellWeight;
            if (params.useGeometry) {
                double sum = 0.0;
                for (int64_t j = 0; j < count; j++)
                    sum += masses[members[j]] * shiftedX[members[j]];
                cellWeight = params.geometry.weight(sum / cellMass - shift[0], box[0]);
            }
            else {
                double sum = 0.0;
                for (int64_t j = 0; j < count; j++)
                    sum += masses[members[j]] * weights[members[j]];
                cellWeight = sum / cellMass;
            }
            const double probability = 1.0 - cellWeight;
            if (!(probability > 0.0))
                continue;
            stats.candidateCells++;
            double u[4];
            philoxUniforms(params.seed, (uint32_t) c, step, 0, DOMAIN_COLLISION, u);
            if (!(u[2] < probability))
                continue;
            stats.collidedCells++;
            stats.collidedParticles += count;

            double momentum[3] = {0.0, 0.0, 0.0};
            for (int64_t j = 0; j < count; j++) {
                const int i = members[j];
                for (int k = 0; k < 3; k++)
                    momentum[k] += masses[i] * velocities[3 * i + k];
            }
            double vcm[3];
            for (int k = 0; k < 3; k++)
                vcm[k] = momentum[k] / cellMass;
            const double cosTheta = 2.0 * u[0] - 1.0;
            const double sinTheta = std::sqrt(std::max(0.0, 1.0 - cosTheta * cosTheta));
            const double phi = (2.0 * M_PI) * u[1];
            const double axis[3] = {sinTheta * std::cos(phi), sinTheta * std::sin(phi), cosTheta};

            relative.resize(3 * count);
            double kinetic = 0.0;
            for (int64_t j = 0; j < count; j++) {
                const int i = members[j];
                const double r[3] = {velocities[3 * i] - vcm[0], velocities[3 * i + 1] - vcm[1], velocities[3 * i + 2] - vcm[2]};
                const double along = r[0] * axis[0] + r[1] * axis[1] + r[2] * axis[2];
                const double cross[3] = {axis[1] * r[2] - axis[2] * r[1], axis[2] * r[0] - axis[0] * r[2],
                                         axis[0] * r[1] - axis[1] * r[0]};
                const double alongFactor = (1.0 - cosA) * along;
                double* out = &relative[3 * j];
                for (int k = 0; k < 3; k++)
                    out[k] = cosA * r[k] + sinA * cross[k] + alongFactor * axis[k];
                kinetic += masses[i] * (out[0] * out[0] + out[1] * out[1] + out[2] * out[2]);
            }
            double scale = 1.0;
            if (params.thermostat) {
                kinetic = 0.5 * kinetic;
                const double shape = 1.5 * (double) (count - 1);
                const double target = params.kT * gammaVariate(params.seed, (uint32_t) c, step, DOMAIN_COLLISION, shape);
                if (kinetic > 0.0)
                    scale = std::sqrt(target / kinetic);
            }
            for (int64_t j = 0; j < count; j++) {
                const int i = members[j];
                for (int k = 0; k < 3; k++)
                    velocities[3 * i + k] = vcm[k] + (params.thermostat ? relative[3 * j + k] * scale : relative[3 * j + k]);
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
