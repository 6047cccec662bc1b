#ifndef OPENMM_MPC_REFERENCE_STREAMING_STEP_KERNEL_H_
#define OPENMM_MPC_REFERENCE_STREAMING_STEP_KERNEL_H_

// MPCStreamingIntegrator's kernel on the Reference and CPU platforms, which both keep positions,
// velocities and forces in ReferencePlatform::PlatformData.

#include "internal/RegionWeight.h"
#include "internal/StreamingStepKernel.h"
#include "internal/SubsetForceImpl.h"
#include "openmm/reference/ReferencePlatform.h"
#include <vector>

namespace OpenMMMPC {

class MPCCollisionForceImpl;

class ReferenceStreamingStepKernel : public IntegrateMPCStreamingStepKernel {
public:
    ReferenceStreamingStepKernel(std::string name, const OpenMM::Platform& platform, OpenMM::ReferencePlatform::PlatformData& data)
        : IntegrateMPCStreamingStepKernel(name, platform), data(data) {}
    void initialize(const OpenMM::System& system, const MPCStreamingIntegrator& integrator);
    void execute(OpenMM::ContextImpl& context, const MPCStreamingIntegrator& integrator, int steps);
    double computeKineticEnergy(OpenMM::ContextImpl& context, const MPCStreamingIntegrator& integrator);
    StreamingDiagnostics diagnostics() const { return stats; }
private:
    /** What the Context's forces allow, read at the start of every step() call (a region may have changed). */
    void makePlan(OpenMM::ContextImpl& context, int groups);
    /** A step at which every particle must be current: a collision, or a thermostat pass that cannot run
     *  on the active particles alone. */
    bool isSyncStep(long long step) const;
    bool isCollisionStep(long long step) const;
    bool isPassStep(long long step) const;
    /** The thermostat passes of ``step`` on the active particles (which hold every particle a pass can touch). */
    void passOnActive(OpenMM::ContextImpl& context, long long step);
    /** The first sync step after ``step``, or ``end`` if none comes before it. */
    long long nextSyncStep(long long step, long long end) const;
    /** Splits the particles into active and inactive for the steps [step, horizonEnd). */
    void selectActive(long long step, long long horizonEnd, double dt, double margin, const double box[3]);
    /** Moves the inactive particles from anchorStep to ``toStep`` in straight lines. */
    void streamInactive(long long toStep, double dt);
    /** Inactive particles (at their streamed positions) where a force can act: should be none. */
    long long countViolations(long long step, double dt, const double box[3]) const;
    void removeMomentum();
    /** The plugin forces on the active particles, summed in the Context's order (as OpenMM sums them). */
    void computeActiveForces(OpenMM::ContextImpl& context);
    /** VerletIntegrator's update of the active particles with activeForces. */
    void leapfrogActive(double dt);
    void fallbackStep(OpenMM::ContextImpl& context, const MPCStreamingIntegrator& integrator);

    OpenMM::ReferencePlatform::PlatformData& data;
    std::vector<double> masses, inverseMasses;
    bool streaming = false;
    std::vector<SubsetForceImpl*> subsetForces;
    std::vector<RegionGeometry> regions; ///< where the forces act
    /** A region a particle must stay clear of by ``extra`` (nm) beyond its reach to be inactive. */
    struct Clearance {
        RegionGeometry region;
        double extra;
    };
    std::vector<Clearance> clearances;
    std::vector<MPCCollisionForceImpl*> collisions;
    bool passesOnActive = false; ///< the thermostat passes run on the active particles, not at sync steps
    std::vector<double> activeMasses;
    std::vector<OpenMM::Vec3> activeVelocities;
    std::vector<int> active, inactive, previousActive;
    std::vector<OpenMM::Vec3> activePositions, activeForces, forceScratch;
    bool subsetChanged = true;
    long long anchorStep = 0; ///< the step at which the inactive particles' positions are current
    StreamingDiagnostics stats;
};

} // namespace OpenMMMPC

#endif
