#ifndef OPENMM_MPC_WEIGHT_SOURCE_H_
#define OPENMM_MPC_WEIGHT_SOURCE_H_

// How the forces obtain the per-particle resolution weight w: from a region (a slab normal to x or
// a sphere, with the cos^2 switch across its buffer) at the current positions, or per particle.

#include <vector>

namespace OpenMMMPC {

/** The resolution region: a slab normal to x (the default, zero widths) or a sphere. */
class RegionSource {
public:
    /** A slab: w = 1 for |x - center| < atomisticWidth/2, cos^2 across the next bufferWidth (nm). */
    void setSlabGeometry(double center, double atomisticWidth, double bufferWidth);
    /** A sphere: w = 1 for r < radius, cos^2 across the shell of width bufferWidth (nm), r the
     *  minimum-image distance to (centerX, centerY, centerZ). */
    void setSphereGeometry(double centerX, double centerY, double centerZ, double radius, double bufferWidth);
    /** Whether the region is a sphere (else a slab). */
    bool usesSphereGeometry() const { return sphere; }
    double getSlabCenter() const { return center[0]; }
    std::vector<double> getSphereCenter() const { return std::vector<double>(center, center + 3); }
    double getAtomisticWidth() const { return atomisticWidth; }
    double getAtomisticRadius() const { return radius; }
    double getBufferWidth() const { return bufferWidth; }
protected:
    bool sphere = false;
    double center[3] = {0.0, 0.0, 0.0};
    double atomisticWidth = 0.0, radius = 0.0, bufferWidth = 0.0;
};

class WeightSource : public RegionSource {
public:
    /** w from the slab at the current positions (leaves per-particle mode). */
    void setSlabGeometry(double center, double atomisticWidth, double bufferWidth);
    /** w from the sphere at the current positions (leaves per-particle mode). */
    void setSphereGeometry(double centerX, double centerY, double centerZ, double radius, double bufferWidth);
    /** Fixed per-particle weights in [0, 1]; switches the force to per-particle mode. */
    void setParticleWeights(const std::vector<double>& weights);
    /** Whether w follows from the region (a slab or a sphere), not from per-particle values. */
    bool usesGeometry() const { return !perParticle; }
    bool usesSlabGeometry() const { return !perParticle && !sphere; }
    const std::vector<double>& getParticleWeights() const { return weights; }
protected:
    bool perParticle = false;
    std::vector<double> weights;
};

/** Whether WeightedLJForce was compiled with its kernel (always, since the kernel is part of every build). */
bool hasWeightedLJKernel();

} // namespace OpenMMMPC

#endif
