#ifndef OPENMM_MPC_WEIGHT_SOURCE_H_
#define OPENMM_MPC_WEIGHT_SOURCE_H_

// How MPCCollisionForce and WeightedLJForce obtain the per-particle resolution weight w.

#include <vector>

namespace OpenMMMPC {

class WeightSource {
public:
    /** w from the slab switching function (cos^2) at the current positions. */
    void setSlabGeometry(double center, double atomisticWidth, double bufferWidth);
    /** Fixed per-particle weights in [0, 1]; switches the force to per-particle mode. */
    void setParticleWeights(const std::vector<double>& weights);
    bool usesSlabGeometry() const { return slab; }
    double getSlabCenter() const { return center; }
    double getAtomisticWidth() const { return atomisticWidth; }
    double getBufferWidth() const { return bufferWidth; }
    const std::vector<double>& getParticleWeights() const { return weights; }
protected:
    bool slab = true;
    double center = 0.0, atomisticWidth = 0.0, bufferWidth = 0.0;
    std::vector<double> weights;
};

/** Whether WeightedLJForce was compiled with its kernel (always, since the kernel is part of every build). */
bool hasWeightedLJKernel();

} // namespace OpenMMMPC

#endif
