// The streaming integrator's evaluation of the foreign forces (a solute's own): through the Context,
// or in a private Context of the solute's own System (docs/theory.md §11, "The solute's forces in a
// Context of their own").

#include "StreamingStepKernel.h"
#include "openmm/Platform.h"
#include "openmm/internal/ContextImpl.h"
#include <algorithm>
#include <cmath>

using namespace OpenMM;
using namespace OpenMMMPC;
using std::vector;

void ReferenceStreamingStepKernel::foreignForcesThroughContext(ContextImpl& context) {
    for (SubsetForceImpl* force : subsetForces)
        force->setSuspended(true);
    try {
        context.calcForcesAndEnergy(true, false, groupsForForeign);
    }
    catch (...) {
        for (SubsetForceImpl* force : subsetForces)
            force->setSuspended(false);
        throw;
    }
    for (SubsetForceImpl* force : subsetForces)
        force->setSuspended(false);
}

void ReferenceStreamingStepKernel::foreignForcesOnSolute(ContextImpl& context) {
    const vector<Vec3>& positions = *data.positions;
    for (size_t k = 0; k < soluteSystemParticles.size(); k++)
        solutePositions[k] = positions[soluteSystemParticles[k]];
    Vec3 a, b, c;
    context.getPeriodicBoxVectors(a, b, c);
    soluteContext->setPeriodicBoxVectors(a, b, c);
    soluteContext->setPositions(solutePositions);
    soluteForces = soluteContext->getState(State::Forces, false, groupsForForeign).getForces();
}

void ReferenceStreamingStepKernel::prepareSoluteContext(ContextImpl& context, const MPCStreamingIntegrator& integrator) {
    useSoluteContext = false;
    const std::shared_ptr<const System> wanted = integrator.getSoluteSystemPointer();
    if (!evaluateForeign || wanted == nullptr)
        return;
    if (wanted != soluteSystem) {
        soluteContext.reset();
        soluteIntegrator.reset();
        soluteSystem = wanted;
        soluteSystemParticles = integrator.getSoluteSystemParticles();
        soluteContextRefused = false;
        for (size_t k = 0; k < soluteSystemParticles.size(); k++) {
            // A particle that is not always integrated would lose its forces between selections.
            soluteContextRefused = soluteContextRefused || !isSolute[soluteSystemParticles[k]];
        }
        if (soluteContextRefused)
            return;
        // The Reference platform: a small solute's forces cost less than the CPU platform's thread-pool
        // wake-ups, which even one thread needs at every evaluation.
        soluteIntegrator.reset(new VerletIntegrator(integrator.getStepSize()));
        soluteContext.reset(new Context(*soluteSystem, *soluteIntegrator, Platform::getPlatformByName("Reference")));
        solutePositions.resize(soluteSystemParticles.size());
        // The caller vouched that these are the Context's foreign forces: check it once, here.
        foreignForcesThroughContext(context);
        foreignForcesOnSolute(context);
        const vector<Vec3>& viaContext = *data.forces;
        double largest = 0.0, worst = 0.0;
        for (size_t k = 0; k < soluteSystemParticles.size(); k++) {
            const Vec3 force = viaContext[soluteSystemParticles[k]];
            const Vec3 difference = force - soluteForces[k];
            largest = std::max(largest, std::sqrt(force.dot(force)));
            worst = std::max(worst, std::sqrt(difference.dot(difference)));
        }
        if (!(worst <= 1e-4 * largest)) {
            soluteContextRefused = true;
            soluteContext.reset();
            soluteIntegrator.reset();
            return;
        }
    }
    useSoluteContext = !soluteContextRefused;
}
