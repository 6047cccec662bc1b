#include "WeightSource.h"
#include "openmm/OpenMMException.h"
#include <cmath>

using namespace OpenMM;
using namespace OpenMMMPC;
using std::vector;

void RegionSource::setSlabGeometry(double center, double atomisticWidth, double bufferWidth) {
    if (!(atomisticWidth >= 0.0) || !(bufferWidth >= 0.0) || !std::isfinite(center))
        throw OpenMMException("setSlabGeometry: widths must be >= 0 and the center finite");
    this->center[0] = center;
    this->center[1] = this->center[2] = 0.0;
    this->atomisticWidth = atomisticWidth;
    this->radius = 0.0;
    this->bufferWidth = bufferWidth;
    sphere = false;
}

void RegionSource::setSphereGeometry(double centerX, double centerY, double centerZ, double radius,
                                     double bufferWidth) {
    if (!(radius >= 0.0) || !(bufferWidth >= 0.0) || !std::isfinite(centerX) || !std::isfinite(centerY) ||
        !std::isfinite(centerZ))
        throw OpenMMException("setSphereGeometry: radius and buffer width must be >= 0 and the center finite");
    center[0] = centerX;
    center[1] = centerY;
    center[2] = centerZ;
    this->atomisticWidth = 0.0;
    this->radius = radius;
    this->bufferWidth = bufferWidth;
    sphere = true;
}

void WeightSource::setSlabGeometry(double center, double atomisticWidth, double bufferWidth) {
    RegionSource::setSlabGeometry(center, atomisticWidth, bufferWidth);
    perParticle = false;
}

void WeightSource::setSphereGeometry(double centerX, double centerY, double centerZ, double radius,
                                     double bufferWidth) {
    RegionSource::setSphereGeometry(centerX, centerY, centerZ, radius, bufferWidth);
    perParticle = false;
}

void WeightSource::setParticleWeights(const vector<double>& weights) {
    for (double w : weights)
        if (!(w >= 0.0 && w <= 1.0))
            throw OpenMMException("setParticleWeights: weights must lie in [0, 1]");
    this->weights = weights;
    perParticle = true;
}

bool OpenMMMPC::hasWeightedLJKernel() {
    return true;
}
