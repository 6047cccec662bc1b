// MPCStreamingIntegrator's kernel factory. The plugin is loaded as a Python extension, not from
// OpenMM's plugin directory, so nothing calls registerKernelFactories(): the integrator's
// constructor registers the factory with each loaded Reference or CPU platform that lacks it.

#include "MPCStreamingIntegrator.h"
#include "StreamingStepKernel.h"
#include "openmm/KernelFactory.h"
#include "openmm/OpenMMException.h"
#include "openmm/Platform.h"
#include <mutex>

using namespace OpenMM;
using namespace OpenMMMPC;

namespace {

class StreamingKernelFactory : public KernelFactory {
public:
    KernelImpl* createKernelImpl(std::string name, const Platform& platform, ContextImpl& context) const {
        if (name != IntegrateMPCStreamingStepKernel::Name())
            throw OpenMMException("openmm-mpc: unknown kernel " + name);
        // The CPU platform keeps positions, velocities and forces in the Reference platform's data too.
        ReferencePlatform::PlatformData& data = *static_cast<ReferencePlatform::PlatformData*>(context.getPlatformData());
        return new ReferenceStreamingStepKernel(name, platform, data);
    }
};

} // namespace

void OpenMMMPC::registerStreamingKernels() {
    static std::mutex guard;
    std::lock_guard<std::mutex> lock(guard);
    const std::vector<std::string> names = {IntegrateMPCStreamingStepKernel::Name()};
    for (int i = 0; i < Platform::getNumPlatforms(); i++) {
        Platform& platform = Platform::getPlatform(i);
        if ((platform.getName() == "Reference" || platform.getName() == "CPU") && !platform.supportsKernels(names))
            platform.registerKernelFactory(names[0], new StreamingKernelFactory());
    }
}
