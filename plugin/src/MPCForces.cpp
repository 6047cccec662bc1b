#include "MPCForces.h"
#include "MPCCollision.h"
#include "SlabWeight.h"
#include "openmm/OpenMMException.h"
#include "openmm/Platform.h"
#include "openmm/System.h"
#include "openmm/internal/ContextImpl.h"
#include "openmm/internal/CustomCPPForceImpl.h"
#include "openmm/internal/ThreadPool.h"
#ifdef OPENMM_MPC_HAVE_LJ_KERNEL
#include "WeightedLJKernel.h"
#endif
#include <algorithm>
#include <cmath>
#include <memory>
#include <thread>

using namespace OpenMM;
using namespace OpenMMMPC;
using std::vector;

namespace {

const double BOLTZMANN = 0.00831446261815324; // kJ/(mol K)

int resolveThreads(ContextImpl& context, int requested) {
    if (requested > 0)
        return requested;
    Platform& platform = context.getPlatform();
    if (platform.getName() == "CPU") {
        try {
            int n = std::stoi(platform.getPropertyValue(context.getOwner(), "Threads"));
            if (n > 0)
                return n;
        }
        catch (...) {
        }
    }
    unsigned int n = std::thread::hardware_concurrency();
    return n > 0 ? (int) n : 1;
}

void orthorhombicBox(ContextImpl& context, double box[3], const char* who) {
    Vec3 a, b, c;
    context.getPeriodicBoxVectors(a, b, c);
    if (a[1] != 0 || a[2] != 0 || b[0] != 0 || b[2] != 0 || c[0] != 0 || c[1] != 0)
        throw OpenMMException(std::string(who) + ": only rectangular periodic boxes are supported");
    box[0] = a[0]; box[1] = b[1]; box[2] = c[2];
}

void checkWeights(const vector<double>& weights, int numParticles, const char* who) {
    if ((int) weights.size() != numParticles)
        throw OpenMMException(std::string(who) + ": the number of particle weights (" + std::to_string(weights.size()) +
                              ") differs from the number of particles (" + std::to_string(numParticles) + ")");
}

SlabGeometryParams slabOf(const WeightSource& source) {
    SlabGeometryParams g;
    g.center = source.getSlabCenter();
    g.atomisticWidth = source.getAtomisticWidth();
    g.bufferWidth = source.getBufferWidth();
    return g;
}

// ----------------------------------------------------------------------------------------------
class MPCCollisionForceImpl : public CustomCPPForceImpl {
public:
    MPCCollisionForceImpl(const MPCCollisionForce& owner) : CustomCPPForceImpl(owner), owner(owner) {
    }
    const MPCCollisionForce& getOwner() const {
        return owner;
    }
    void initialize(ContextImpl& context) {
        CustomCPPForceImpl::initialize(context);
        const System& system = context.getSystem();
        masses.resize(system.getNumParticles());
        for (int i = 0; i < system.getNumParticles(); i++)
            masses[i] = system.getParticleMass(i);
        copyParameters(context);
        int threads = resolveThreads(context, owner.getNumThreads());
        if (threads > 1)
            pool.reset(new ThreadPool(threads));
    }
    double computeForce(ContextImpl& context, const vector<Vec3>& positions, vector<Vec3>& forces) {
        return 0.0;
    }
    double calcForcesAndEnergy(ContextImpl& context, bool includeForces, bool includeEnergy, int groups) {
        return 0.0; // no force, no energy: skip the kernel's per-step copy of a zero force array
    }
    void updateContextState(ContextImpl& context, bool& forcesInvalid) {
        long long step = context.getStepCount();
        int interval = owner.getCollisionInterval();
        const bool collisionStep = step > 0 && step % interval == 0;
        const bool passStep = !collisionStep && passParams.thermostatOnly && owner.isThermostatPassStep(step);
        if (!collisionStep && !passStep)
            return;
        context.getPositions(positions);
        context.getVelocities(velocities);
        double box[3];
        orthorhombicBox(context, box, "MPCCollisionForce");
        const double* w = params.useGeometry ? nullptr : weights.data();
        if (collisionStep) {
            long long collisionIndex = step / interval;
            lastStats = collider.collide(params, (int) masses.size(), &positions[0][0], &velocities[0][0], masses.data(),
                                         w, box, collisionIndex, pool.get());
            lastCollisionIndex = collisionIndex;
        }
        else // a thermostat pass, keyed on the step itself
            collider.collide(passParams, (int) masses.size(), &positions[0][0], &velocities[0][0], masses.data(), w, box,
                             step, pool.get());
        context.setVelocities(velocities);
    }
    void updateParametersInContext(ContextImpl& context) {
        copyParameters(context);
    }
    vector<long long> getLastStats() const {
        return {lastCollisionIndex, lastStats.occupiedCells, lastStats.candidateCells, lastStats.collidedCells,
                lastStats.collidedParticles};
    }
private:
    void copyParameters(ContextImpl& context) {
        params = owner.collisionParams();
        passParams = params;
        passParams.thermostatOnly = owner.getThermostatPasses() > 0;
        if (passParams.thermostatOnly && !(params.thermostat && (params.thermostatBufferCells || params.thermostatAtomisticCells)))
            throw OpenMMException("MPCCollisionForce: thermostat passes need the thermostat with buffer or atomistic cells");
        if (!params.useGeometry) {
            checkWeights(owner.getParticleWeights(), (int) masses.size(), "MPCCollisionForce");
            weights = owner.getParticleWeights();
        }
    }
    const MPCCollisionForce& owner;
    CollisionParams params, passParams; ///< the collision's, and the thermostat pass's (thermostatOnly set when there are passes)
    MPCCollider collider;
    vector<double> masses, weights;
    vector<Vec3> positions, velocities;
    std::unique_ptr<ThreadPool> pool;
    CollisionStats lastStats;
    long long lastCollisionIndex = -1;
};

// ----------------------------------------------------------------------------------------------
class BufferForceImpl : public CustomCPPForceImpl {
public:
    BufferForceImpl(const BufferForce& owner) : CustomCPPForceImpl(owner), owner(owner) {
    }
    const BufferForce& getOwner() const {
        return owner;
    }
    void initialize(ContextImpl& context) {
        CustomCPPForceImpl::initialize(context);
        geometry.center = owner.getSlabCenter();
        geometry.atomisticWidth = owner.getAtomisticWidth();
        geometry.bufferWidth = owner.getBufferWidth();
        copyTable();
    }
    double computeForce(ContextImpl& context, const vector<Vec3>& positions, vector<Vec3>& forces) {
        double box[3];
        orthorhombicBox(context, box, "BufferForce");
        const double lx = box[0];
        const int intervals = (int) table.size() - 1;
        const double h = lx / intervals;
        double energy = 0.0;
        for (size_t i = 0; i < positions.size(); i++) {
            forces[i] = Vec3();
            double x = positions[i][0];
            if (!geometry.inBuffer(x, lx))
                continue;
            x -= lx * std::floor(x / lx);
            double scaled = x / h;
            int node = std::min(std::max((int) std::floor(scaled), 0), intervals - 1);
            double t = scaled - node;
            double f0 = table[node], f1 = table[node + 1];
            forces[i][0] = f0 + t * (f1 - f0);
            energy -= h * (cumulative[node] + t * f0 + 0.5 * t * t * (f1 - f0));
        }
        return energy;
    }
    void updateParametersInContext(ContextImpl& context) {
        copyTable();
    }
private:
    void copyTable() {
        table = owner.getTable();
        if (table.size() < 2)
            throw OpenMMException("BufferForce: the table needs at least 2 values");
        // cumulative[k] = integral from node 0 to node k of the interpolant, in units of the spacing h
        cumulative.assign(table.size(), 0.0);
        for (size_t k = 1; k < table.size(); k++)
            cumulative[k] = cumulative[k - 1] + 0.5 * (table[k - 1] + table[k]);
    }
    const BufferForce& owner;
    SlabGeometryParams geometry;
    vector<double> table, cumulative; // cumulative: in units of the node spacing h (h follows the current box)
};

#ifdef OPENMM_MPC_HAVE_LJ_KERNEL
// ----------------------------------------------------------------------------------------------
class WeightedLJForceImpl : public CustomCPPForceImpl {
public:
    WeightedLJForceImpl(const WeightedLJForce& owner) : CustomCPPForceImpl(owner), owner(owner) {
    }
    const WeightedLJForce& getOwner() const {
        return owner;
    }
    void initialize(ContextImpl& context) {
        CustomCPPForceImpl::initialize(context);
        numParticles = context.getSystem().getNumParticles();
        copyParameters();
        int threads = resolveThreads(context, owner.getNumThreads());
        // On the Reference platform the list is rebuilt at every evaluation (skin 0): the forces then
        // depend on the current positions only, so a restart from a checkpoint is bit-identical.
        const double skin = context.getPlatform().getName() == "Reference" ? 0.0 : owner.getSkin();
        kernel.reset(new WeightedLJKernel(owner.getSigma(), owner.getEpsilon(), owner.getCutoff(), skin, threads));
        kernel->setCapDistance(owner.getCapDistance());
        virial.assign(9, 0.0);
    }
    double computeForce(ContextImpl& context, const vector<Vec3>& positions, vector<Vec3>& forces) {
        double box[3];
        orthorhombicBox(context, box, "WeightedLJForce");
        if (owner.getCutoff() > 0.5 * std::min(box[0], std::min(box[1], box[2])))
            throw OpenMMException("WeightedLJForce: the cutoff must not exceed half the smallest box length");
        if (slab) {
            weights.resize(positions.size());
            for (size_t i = 0; i < positions.size(); i++)
                weights[i] = geometry.weight(positions[i][0], box[0]);
        }
        std::fill(forces.begin(), forces.end(), Vec3());
        std::fill(virial.begin(), virial.end(), 0.0);
        return kernel->compute(positions, weights, Vec3(box[0], box[1], box[2]), forces, virial.data());
    }
    void updateParametersInContext(ContextImpl& context) {
        copyParameters();
    }
    const vector<double>& getVirial() const {
        return virial;
    }
private:
    void copyParameters() {
        slab = owner.usesSlabGeometry();
        geometry = slabOf(owner);
        if (!slab) {
            checkWeights(owner.getParticleWeights(), numParticles, "WeightedLJForce");
            weights = owner.getParticleWeights();
        }
    }
    const WeightedLJForce& owner;
    int numParticles = 0;
    bool slab = true;
    SlabGeometryParams geometry;
    vector<double> weights, virial;
    std::unique_ptr<WeightedLJKernel> kernel;
};
#endif

} // namespace

// ----------------------------------------------------------------------------------------------
void WeightSource::setSlabGeometry(double center, double atomisticWidth, double bufferWidth) {
    if (!(atomisticWidth >= 0.0) || !(bufferWidth >= 0.0) || !std::isfinite(center))
        throw OpenMMException("setSlabGeometry: widths must be >= 0 and the center finite");
    this->center = center;
    this->atomisticWidth = atomisticWidth;
    this->bufferWidth = bufferWidth;
    slab = true;
}

void WeightSource::setParticleWeights(const vector<double>& weights) {
    for (double w : weights)
        if (!(w >= 0.0 && w <= 1.0))
            throw OpenMMException("setParticleWeights: weights must lie in [0, 1]");
    this->weights = weights;
    slab = false;
}

// ----------------------------------------------------------------------------------------------
MPCCollisionForce::MPCCollisionForce(double cellSize, int collisionInterval, double rotationAngle, unsigned long long seed)
    : cellSize(cellSize), rotationAngle(rotationAngle), collisionInterval(collisionInterval), seed(seed) {
    if (!(cellSize > 0.0))
        throw OpenMMException("MPCCollisionForce: cellSize must be > 0");
    if (collisionInterval < 1)
        throw OpenMMException("MPCCollisionForce: collisionInterval must be >= 1");
}

void MPCCollisionForce::setThermostat(bool enabled, double temperature) {
    if (enabled && !(temperature > 0.0))
        throw OpenMMException("MPCCollisionForce: the thermostat temperature must be > 0");
    thermostat = enabled;
    this->temperature = temperature;
}

void MPCCollisionForce::setThermostatPasses(int passes) {
    if (passes < 0 || passes >= collisionInterval)
        throw OpenMMException("MPCCollisionForce: thermostat passes between collisions must be in [0, collisionInterval)");
    thermostatPasses = passes;
}

bool MPCCollisionForce::isThermostatPassStep(long long step) const {
    const long long n = collisionInterval, m = thermostatPasses, offset = step % n;
    if (step <= 0 || offset == 0 || m <= 0)
        return false;
    const long long j = (offset * (m + 1) + n - 1) / n; // the only candidate: ceil(offset (m + 1) / n)
    return j <= m && (j * n) / (m + 1) == offset;
}

CollisionParams MPCCollisionForce::collisionParams() const {
    CollisionParams params;
    params.cellSize = cellSize;
    params.rotationAngle = rotationAngle;
    params.seed = seed;
    params.useGeometry = usesSlabGeometry();
    params.geometry = slabOf(*this);
    params.thermostat = thermostat;
    params.kT = BOLTZMANN * temperature;
    params.thermostatBufferCells = thermostatBufferCells;
    params.thermostatAtomisticCells = thermostatAtomisticCells;
    return params;
}

void MPCCollisionForce::setNumThreads(int numThreads) {
    this->numThreads = std::max(0, numThreads);
}

ForceImpl* MPCCollisionForce::createImpl() const {
    return new MPCCollisionForceImpl(*this);
}

void MPCCollisionForce::updateParametersInContext(Context& context) {
    dynamic_cast<MPCCollisionForceImpl&>(getImplInContext(context)).updateParametersInContext(getContextImpl(context));
}

vector<long long> MPCCollisionForce::getLastCollisionStats(Context& context) const {
    return dynamic_cast<const MPCCollisionForceImpl&>(getImplInContext(context)).getLastStats();
}

vector<double> MPCCollisionForce::collide(const vector<double>& positions, const vector<double>& velocities,
                                          const vector<double>& masses, const vector<double>& boxLengths,
                                          long long collisionIndex, int numThreads) const {
    int n = (int) masses.size();
    if ((int) positions.size() != 3 * n || (int) velocities.size() != 3 * n)
        throw OpenMMException("collide: positions and velocities need 3 values per mass");
    if (boxLengths.size() != 3)
        throw OpenMMException("collide: boxLengths needs 3 values");
    const CollisionParams params = collisionParams();
    if (!params.useGeometry)
        checkWeights(weights, n, "collide");
    vector<double> result = velocities;
    std::unique_ptr<ThreadPool> pool;
    if (numThreads > 1)
        pool.reset(new ThreadPool(numThreads));
    MPCCollider collider;
    collider.collide(params, n, positions.data(), result.data(), masses.data(), params.useGeometry ? nullptr : weights.data(),
                     boxLengths.data(), collisionIndex, pool.get());
    return result;
}

// ----------------------------------------------------------------------------------------------
BufferForce::BufferForce(const vector<double>& table, double center, double atomisticWidth, double bufferWidth)
    : center(center), atomisticWidth(atomisticWidth), bufferWidth(bufferWidth) {
    setTable(table);
    if (!(atomisticWidth >= 0.0) || !(bufferWidth >= 0.0))
        throw OpenMMException("BufferForce: widths must be >= 0");
}

void BufferForce::setTable(const vector<double>& table) {
    if (table.size() < 2)
        throw OpenMMException("BufferForce: the table needs at least 2 values");
    this->table = table;
}

ForceImpl* BufferForce::createImpl() const {
    return new BufferForceImpl(*this);
}

void BufferForce::updateParametersInContext(Context& context) {
    dynamic_cast<BufferForceImpl&>(getImplInContext(context)).updateParametersInContext(getContextImpl(context));
}

// ----------------------------------------------------------------------------------------------
WeightedLJForce::WeightedLJForce(double sigma, double epsilon, double cutoff, double skin)
    : sigma(sigma), epsilon(epsilon), cutoff(cutoff), skin(skin) {
    if (!(sigma > 0.0) || !(epsilon >= 0.0) || !(cutoff > 0.0) || !(skin >= 0.0))
        throw OpenMMException("WeightedLJForce: sigma, cutoff must be > 0, epsilon, skin >= 0");
}

void WeightedLJForce::setCapDistance(double capDistance) {
    if (!(capDistance >= 0.0) || !(capDistance < cutoff))
        throw OpenMMException("WeightedLJForce: the cap distance must be in [0, cutoff)");
    this->capDistance = capDistance;
}

void WeightedLJForce::setNumThreads(int numThreads) {
    this->numThreads = std::max(0, numThreads);
}

ForceImpl* WeightedLJForce::createImpl() const {
#ifdef OPENMM_MPC_HAVE_LJ_KERNEL
    return new WeightedLJForceImpl(*this);
#else
    throw OpenMMException("WeightedLJForce: this build of openmm-mpc has no weighted-LJ kernel");
#endif
}

void WeightedLJForce::updateParametersInContext(Context& context) {
#ifdef OPENMM_MPC_HAVE_LJ_KERNEL
    dynamic_cast<WeightedLJForceImpl&>(getImplInContext(context)).updateParametersInContext(getContextImpl(context));
#endif
}

vector<double> WeightedLJForce::getLastVirial(Context& context) const {
#ifdef OPENMM_MPC_HAVE_LJ_KERNEL
    return dynamic_cast<const WeightedLJForceImpl&>(getImplInContext(context)).getVirial();
#else
    return vector<double>(9, 0.0);
#endif
}

bool OpenMMMPC::hasWeightedLJKernel() {
#ifdef OPENMM_MPC_HAVE_LJ_KERNEL
    return true;
#else
    return false;
#endif
}
