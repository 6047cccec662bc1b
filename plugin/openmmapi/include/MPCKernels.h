#ifndef OPENMM_MPC_KERNELS_H_
#define OPENMM_MPC_KERNELS_H_

// The kernels the plugin's ForceImpls ask their platform for, as OpenMM's own kernels.h does.
// Header-only on purpose: a platform's kernel library (platforms/opencl, platforms/cuda) is loaded
// beside the main extension without seeing its symbols, so everything a kernel needs from the API
// side (CollisionParams, CollisionStats, RegionGeometry) is inline.

#include "internal/CollisionParams.h"
#include "openmm/KernelImpl.h"
#include "openmm/System.h"
#include "openmm/internal/ContextImpl.h"
#include <string>
#include <vector>

namespace OpenMMMPC {

/**
 * One MPC collision (or thermostat pass) on the Context's current positions and velocities.
 * Reference and CPU: the host collider (platforms/cpu); OpenCL (and CUDA where built): the
 * common-compute kernel (platforms/common), which works on the device arrays in place.
 */
class ApplyMPCCollisionKernel : public OpenMM::KernelImpl {
public:
    static std::string Name() { return "ApplyMPCCollision"; }
    ApplyMPCCollisionKernel(const std::string& name, const OpenMM::Platform& platform) : KernelImpl(name, platform) {}
    /** Masses come from the System; numThreads matters to the host collider only. */
    virtual void initialize(const OpenMM::System& system, int numThreads) = 0;
    /** Per-particle mode: w of each particle, by System index (called again after updateParametersInContext). */
    virtual void setParticleWeights(const std::vector<double>& weights) = 0;
    /** Particles (System indices) that never collide (a solute): in no cell, velocities untouched; the
     *  random numbers are keyed on cells, so the others collide as they would without them. */
    virtual void setNonCollidingParticles(const std::vector<int>& particles) = 0;
    /** Collide; ``index`` is the collision index (a pass: the MD step), ``box`` the orthorhombic box lengths. */
    virtual CollisionStats collide(OpenMM::ContextImpl& context, const CollisionParams& params, const double box[3],
                                   long long index) = 0;
    /** Which kernel this is, for the run's log: e.g. "CPU collider (2 threads)", "OpenCL common kernel (double)". */
    virtual std::string describe() const = 0;
};

/** What the two force kernels share: an evaluation into the platform's buffers, and a description. */
class CalcDeviceForceKernel : public OpenMM::KernelImpl {
public:
    CalcDeviceForceKernel(const std::string& name, const OpenMM::Platform& platform) : KernelImpl(name, platform) {}
    /** Adds the forces to the platform's force buffer and the energy to its energy buffer; returns 0. */
    virtual double execute(OpenMM::ContextImpl& context, bool includeForces, bool includeEnergy) = 0;
    /** Which kernel this is, for the run's log. */
    virtual std::string describe() const = 0;
};

/**
 * The buffer force (BufferForce.h) as a platform kernel, for the device (platforms/common).
 * BufferForceImpl asks for it where the platform has it and otherwise computes on the host.
 */
class CalcBufferForceKernel : public CalcDeviceForceKernel {
public:
    static std::string Name() { return "CalcBufferForce"; }
    CalcBufferForceKernel(const std::string& name, const OpenMM::Platform& platform) : CalcDeviceForceKernel(name, platform) {}
    /** The table (at least two values), the region, whether the layer's mean force is subtracted
     *  from each of its particles, and the motion correction; called again when any changes. */
    virtual void setParameters(const std::vector<double>& table, const RegionGeometry& geometry, bool removeNetForce,
                               const MotionCorrection& correction) = 0;
};

/**
 * The weighted LJ force (WeightedLJForce.h) as a platform kernel, for the device (platforms/common):
 * w evaluated on the device from the region, or per-particle values uploaded when they change.
 * WeightedLJForceImpl asks for it where the platform has it and otherwise computes on the host.
 */
class CalcWeightedLJForceKernel : public CalcDeviceForceKernel {
public:
    static std::string Name() { return "CalcWeightedLJForce"; }
    CalcWeightedLJForceKernel(const std::string& name, const OpenMM::Platform& platform)
        : CalcDeviceForceKernel(name, platform) {}
    /** The pair parameters (nm, kJ/mol), fixed for the Context's lifetime. */
    virtual void initialize(const OpenMM::System& system, double sigma, double epsilon, double cutoff, double capDistance) = 0;
    /** w from ``geometry`` at every evaluation, or (fromGeometry false) the per-particle ``weights`` by System index. */
    virtual void setWeights(bool fromGeometry, const RegionGeometry& geometry, const std::vector<double>& weights) = 0;
    /** The solute (WeightedLJForce::setSoluteParticles), already checked; empty: none. */
    virtual void setSolute(const std::vector<int>& indices, const std::vector<double>& sigmas,
                           const std::vector<double>& epsilons) = 0;
};

} // namespace OpenMMMPC

#endif
