#include "WeightedLJForce.h"
#include "internal/WeightedLJForceImpl.h"
#include "openmm/OpenMMException.h"
#include <algorithm>

using namespace OpenMM;
using namespace OpenMMMPC;
using std::vector;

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
    return new WeightedLJForceImpl(*this);
}

void WeightedLJForce::updateParametersInContext(Context& context) {
    dynamic_cast<WeightedLJForceImpl&>(getImplInContext(context)).updateParametersInContext(getContextImpl(context));
}

vector<double> WeightedLJForce::getLastVirial(Context& context) const {
    return dynamic_cast<const WeightedLJForceImpl&>(getImplInContext(context)).getVirial();
}
