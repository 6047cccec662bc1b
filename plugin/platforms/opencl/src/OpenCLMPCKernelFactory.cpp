// The OpenCL kernel library: the common-compute kernels with an OpenCLContext. Python loads it
// (openmm_mpc/backends/native/device.py) and calls registerKernelFactories, the entry point that
// OpenMM's own Platform::loadPluginLibrary calls too, so it could also live in OpenMM's plugin folder.

#include "OpenCLMPCKernelFactory.h"
#include "CommonKernelFactory.h"
#include "openmm/internal/ContextImpl.h"
#include "openmm/internal/windowsExport.h"
#include "openmm/opencl/OpenCLContext.h"
#include "openmm/opencl/OpenCLPlatform.h"

using namespace OpenMM;
using namespace OpenMMMPC;

extern "C" OPENMM_EXPORT void registerKernelFactories() {
    for (int i = 0; i < Platform::getNumPlatforms(); i++) {
        Platform& platform = Platform::getPlatform(i);
        if (platform.getName() == "OpenCL")
            for (const std::string& name : commonKernelNames())
                platform.registerKernelFactory(name, new OpenCLMPCKernelFactory());
    }
}

KernelImpl* OpenCLMPCKernelFactory::createKernelImpl(std::string name, const Platform& platform, ContextImpl& context) const {
    // With several devices OpenMM integrates on the first context, so the kernels work there.
    OpenCLPlatform::PlatformData& data = *static_cast<OpenCLPlatform::PlatformData*>(context.getPlatformData());
    return createCommonKernel(name, platform, *data.contexts[0], "OpenCLMPCKernelFactory");
}
