#ifndef OPENMM_MPC_STREAMING_STEP_KERNEL_H_
#define OPENMM_MPC_STREAMING_STEP_KERNEL_H_

// The kernel interface of MPCStreamingIntegrator (as OpenMM's kernels.h declares its integrators').

#include "MPCStreamingIntegrator.h"
#include "openmm/KernelImpl.h"
#include "openmm/System.h"
#include "openmm/internal/ContextImpl.h"
#include <iostream>
#include <string>

namespace OpenMMMPC {

/** What a streaming kernel reports about its last step() call. */
struct StreamingDiagnostics {
    bool streaming = false;
    int numActive = 0;
    int numForced = 0;
    long long numSelections = 0;
    long long numViolations = 0;
    bool soluteContext = false;
};

class IntegrateMPCStreamingStepKernel : public OpenMM::KernelImpl {
public:
    static std::string Name() { return "IntegrateMPCStreamingStep"; }
    IntegrateMPCStreamingStepKernel(std::string name, const OpenMM::Platform& platform) : KernelImpl(name, platform) {}
    virtual void initialize(const OpenMM::System& system, const MPCStreamingIntegrator& integrator) = 0;
    /** ``steps`` MD steps; every particle current on return. */
    virtual void execute(OpenMM::ContextImpl& context, const MPCStreamingIntegrator& integrator, int steps) = 0;
    /** Kinetic energy at the full step (the leapfrog velocities shifted by half a step of force, as VerletIntegrator). */
    virtual double computeKineticEnergy(OpenMM::ContextImpl& context, const MPCStreamingIntegrator& integrator) = 0;
    virtual StreamingDiagnostics diagnostics() const = 0;
    /** The state a continuation needs (the flights' anchors and the sets), for Context checkpoints. */
    virtual void createCheckpoint(std::ostream& stream) const = 0;
    virtual void loadCheckpoint(std::istream& stream) = 0;
};

} // namespace OpenMMMPC

#endif
