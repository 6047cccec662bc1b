#include "WeightedLJForce.h"
#include "internal/WeightedLJForceImpl.h"
#include "openmm/OpenMMException.h"
#include <algorithm>
#include <cmath>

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

void WeightedLJForce::setSoluteParticles(const vector<int>& indices, const vector<double>& sigmas,
                                         const vector<double>& epsilons) {
    if (sigmas.size() != indices.size() || epsilons.size() != indices.size())
        throw OpenMMException("WeightedLJForce: setSoluteParticles needs one sigma and one epsilon per index");
    vector<int> sorted(indices);
    std::sort(sorted.begin(), sorted.end());
    if (std::adjacent_find(sorted.begin(), sorted.end()) != sorted.end() || (!sorted.empty() && sorted[0] < 0))
        throw OpenMMException("WeightedLJForce: solute indices must be distinct and >= 0");
    for (size_t k = 0; k < indices.size(); k++)
        if (!(sigmas[k] >= 0.0) || !(epsilons[k] >= 0.0) || !std::isfinite(sigmas[k]) || !std::isfinite(epsilons[k]))
            throw OpenMMException("WeightedLJForce: solute sigma and epsilon must be >= 0");
    soluteIndices = indices;
    soluteSigmas = sigmas;
    soluteEpsilons = epsilons;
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

std::string WeightedLJForce::getKernelName(Context& context) const {
    return dynamic_cast<const WeightedLJForceImpl&>(getImplInContext(context)).describeKernel();
}
