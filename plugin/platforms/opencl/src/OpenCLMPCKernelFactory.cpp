// The OpenCL kernel library: the common-compute kernels with an OpenCLContext. Python loads it
// (openmm_mpc/backends/native/device.py) and calls registerKernelFactories, the entry point that
// OpenMM's own Platform::loadPluginLibrary calls too, so it could also live in OpenMM's plugin folder.

#include "OpenCLMPCKernelFactory.h"
#include "CommonBufferForceKernel.h"
#include "CommonMPCKernels.h"
#include "CommonWeightedLJForceKernel.h"
#include "openmm/OpenMMException.h"
#include "openmm/internal/ContextImpl.h"
#include "openmm/internal/windowsExport.h"
#include "openmm/opencl/OpenCLContext.h"
#include "openmm/opencl/OpenCLPlatform.h"

using namespace OpenMM;
using namespace OpenMMMPC;

extern "C" OPENMM_EXPORT void registerKernelFactories() {
    for (int i = 0; i < Platform::getNumPlatforms(); i++) {
        Platform& platform = Platform::getPlatform(i);
        if (platform.getName() == "OpenCL") {
            platform.registerKernelFactory(ApplyMPCCollisionKernel::Name(), new OpenCLMPCKernelFactory());
            platform.registerKernelFactory(CalcBufferForceKernel::Name(), new OpenCLMPCKernelFactory());
            platform.registerKernelFactory(CalcWeightedLJForceKernel::Name(), new OpenCLMPCKernelFactory());
        }
    }
}

KernelImpl* OpenCLMPCKernelFactory::createKernelImpl(std::string name, const Platform& platform, ContextImpl& context) const {
    // With several devices OpenMM integrates on the first context, so the collision works there.
    OpenCLPlatform::PlatformData& data = *static_cast<OpenCLPlatform::PlatformData*>(context.getPlatformData());
    ComputeContext& cc = *data.contexts[0];
    if (name == ApplyMPCCollisionKernel::Name())
        return new CommonApplyMPCCollisionKernel(name, platform, cc);
    if (name == CalcBufferForceKernel::Name())
        return new CommonCalcBufferForceKernel(name, platform, cc);
    if (name == CalcWeightedLJForceKernel::Name())
        return new CommonCalcWeightedLJForceKernel(name, platform, cc);
    throw OpenMMException("OpenCLMPCKernelFactory: no kernel named " + name);
}
