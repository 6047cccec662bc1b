#include "MPCStreamingIntegrator.h"
#include "internal/StreamingStepKernel.h"
#include "openmm/OpenMMException.h"
#include "openmm/serialization/XmlSerializer.h"
#include "openmm/internal/ContextImpl.h"
#include <algorithm>
#include <cmath>
#include <string>

using namespace OpenMM;
using namespace OpenMMMPC;
using std::string;
using std::vector;

MPCStreamingIntegrator::MPCStreamingIntegrator(double stepSize) {
    if (!(stepSize > 0.0) || !std::isfinite(stepSize))
        throw OpenMMException("MPCStreamingIntegrator: stepSize must be a finite time step > 0 (ps)");
    setStepSize(stepSize);
    setConstraintTolerance(1e-5);
    // A Context checks its platform's kernels before initialize() runs: register them now.
    registerStreamingKernels();
}

void MPCStreamingIntegrator::setReachMargin(double margin) {
    if (!(margin >= 0.0) || !std::isfinite(margin))
        throw OpenMMException("MPCStreamingIntegrator: reachMargin must be a finite length >= 0 (nm)");
    reachMargin = margin;
}

void MPCStreamingIntegrator::setSoluteSystem(const System& system, const vector<int>& particles) {
    if ((int) particles.size() != system.getNumParticles())
        throw OpenMMException("MPCStreamingIntegrator: setSoluteSystem needs one Context particle per particle of the "
                              "solute System");
    vector<int> sorted = particles;
    std::sort(sorted.begin(), sorted.end());
    if (!sorted.empty() && (sorted[0] < 0 || std::adjacent_find(sorted.begin(), sorted.end()) != sorted.end()))
        throw OpenMMException("MPCStreamingIntegrator: setSoluteSystem's particles must be distinct indices >= 0");
    if (context != nullptr && !sorted.empty() && sorted.back() >= context->getSystem().getNumParticles())
        throw OpenMMException("MPCStreamingIntegrator: setSoluteSystem's particles must be particles of the Context");
    // A copy through the serializer: System owns its forces and cannot be copied otherwise.
    soluteSystem.reset(XmlSerializer::clone<System>(system));
    soluteSystemParticles = particles;
}

const System& MPCStreamingIntegrator::getSoluteSystem() const {
    if (soluteSystem == nullptr)
        throw OpenMMException("MPCStreamingIntegrator: no solute System was set");
    return *soluteSystem;
}

void MPCStreamingIntegrator::initialize(ContextImpl& contextRef) {
    if (owner != nullptr && &contextRef.getOwner() != owner)
        throw OpenMMException("MPCStreamingIntegrator: this integrator is already bound to a context");
    const System& system = contextRef.getSystem();
    if (system.getNumConstraints() > 0)
        throw OpenMMException("MPCStreamingIntegrator: constraints are not supported");
    for (int i = 0; i < system.getNumParticles(); i++)
        if (system.isVirtualSite(i))
            throw OpenMMException("MPCStreamingIntegrator: virtual sites are not supported");
    for (int i : soluteSystemParticles)
        if (i >= system.getNumParticles())
            throw OpenMMException("MPCStreamingIntegrator: setSoluteSystem's particles must be particles of the Context");
    context = &contextRef;
    owner = &contextRef.getOwner();
    kernel = context->getPlatform().createKernel(IntegrateMPCStreamingStepKernel::Name(), contextRef);
    kernel.getAs<IntegrateMPCStreamingStepKernel>().initialize(system, *this);
    hasKernel = true;
}

void MPCStreamingIntegrator::cleanup() {
    kernel = Kernel();
    hasKernel = false;
}

vector<string> MPCStreamingIntegrator::getKernelNames() {
    return {IntegrateMPCStreamingStepKernel::Name()};
}

double MPCStreamingIntegrator::computeKineticEnergy() {
    return kernel.getAs<IntegrateMPCStreamingStepKernel>().computeKineticEnergy(*context, *this);
}

void MPCStreamingIntegrator::step(int steps) {
    if (context == nullptr)
        throw OpenMMException("MPCStreamingIntegrator: this integrator is not bound to a context");
    if (steps < 0)
        throw OpenMMException("MPCStreamingIntegrator: steps must be >= 0");
    kernel.getAs<IntegrateMPCStreamingStepKernel>().execute(*context, *this, steps);
}

void MPCStreamingIntegrator::createCheckpoint(std::ostream& stream) const {
    if (hasKernel)
        static_cast<const IntegrateMPCStreamingStepKernel&>(kernel.getImpl()).createCheckpoint(stream);
}

void MPCStreamingIntegrator::loadCheckpoint(std::istream& stream) {
    if (hasKernel)
        kernel.getAs<IntegrateMPCStreamingStepKernel>().loadCheckpoint(stream);
}

StreamingDiagnostics MPCStreamingIntegrator::diagnostics() const {
    if (!hasKernel)
        return StreamingDiagnostics();
    return static_cast<const IntegrateMPCStreamingStepKernel&>(kernel.getImpl()).diagnostics();
}

bool MPCStreamingIntegrator::usesStreaming() const { return diagnostics().streaming; }
int MPCStreamingIntegrator::getNumActiveParticles() const { return diagnostics().numActive; }
int MPCStreamingIntegrator::getNumForcedParticles() const { return diagnostics().numForced; }
long long MPCStreamingIntegrator::getNumSelections() const { return diagnostics().numSelections; }
long long MPCStreamingIntegrator::getNumViolations() const { return diagnostics().numViolations; }
bool MPCStreamingIntegrator::usesSoluteContext() const { return diagnostics().soluteContext; }
