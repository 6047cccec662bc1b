#include "MPCCollisionForce.h"
#include "internal/CollisionParams.h"
#include "internal/ImplUtilities.h"
#include "internal/MPCCollisionForceImpl.h"
#include "openmm/OpenMMException.h"
#include <algorithm>

using namespace OpenMM;
using namespace OpenMMMPC;
using std::vector;

namespace {
const double BOLTZMANN = 0.00831446261815324; // kJ/(mol K)
}

MPCCollisionForce::MPCCollisionForce(double cellSize, int collisionInterval, double rotationAngle, unsigned long long seed)
    : cellSize(cellSize), rotationAngle(rotationAngle), collisionInterval(collisionInterval), seed(seed) {
    if (!(cellSize > 0.0))
        throw OpenMMException("MPCCollisionForce: cellSize must be > 0");
    if (collisionInterval < 1)
        throw OpenMMException("MPCCollisionForce: collisionInterval must be >= 1");
    for (const CollisionOption& option : collisionOptions())
        options[option.name] = false;
}

void MPCCollisionForce::setOption(const std::string& name, bool value) {
    auto option = options.find(name);
    if (option == options.end()) {
        std::string allowed;
        for (const CollisionOption& known : collisionOptions())
            allowed += std::string(allowed.empty() ? "" : ", ") + known.name;
        throw OpenMMException("MPCCollisionForce: unknown option '" + name + "'; allowed: " + allowed);
    }
    option->second = value;
}

bool MPCCollisionForce::getOption(const std::string& name) const {
    auto option = options.find(name);
    if (option == options.end())
        throw OpenMMException("MPCCollisionForce: unknown option '" + name + "'");
    return option->second;
}

vector<std::string> MPCCollisionForce::getOptionNames() const {
    vector<std::string> names;
    for (const CollisionOption& option : collisionOptions())
        names.push_back(option.name);
    return names;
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
    params.useGeometry = usesGeometry();
    params.geometry = geometryOf(*this);
    params.thermostat = thermostat;
    params.kT = BOLTZMANN * temperature;
    for (const CollisionOption& option : collisionOptions())
        params.*option.member = options.at(option.name);
    return params;
}

void MPCCollisionForce::setNonCollidingParticles(const std::vector<int>& indices) {
    std::vector<int> sorted(indices);
    std::sort(sorted.begin(), sorted.end());
    if (std::adjacent_find(sorted.begin(), sorted.end()) != sorted.end() || (!sorted.empty() && sorted[0] < 0))
        throw OpenMM::OpenMMException("MPCCollisionForce: non-colliding particle indices must be distinct and >= 0");
    nonColliding = indices;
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

std::string MPCCollisionForce::getKernelName(Context& context) const {
    return dynamic_cast<const MPCCollisionForceImpl&>(getImplInContext(context)).describeKernel();
}
