#include "WeightSource.h"
#include "openmm/OpenMMException.h"
#include <cmath>

using namespace OpenMM;
using namespace OpenMMMPC;
using std::vector;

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

bool OpenMMMPC::hasWeightedLJKernel() {
    return true;
}
