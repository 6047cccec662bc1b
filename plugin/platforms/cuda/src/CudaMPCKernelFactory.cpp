// The CUDA kernel library: the same common-compute kernels with a CudaContext. Built only where the
// CUDA platform's headers and library are found (setup.py says so when they are not); it is the
// OpenCL factory with CudaPlatform's PlatformData.

#include "CommonKernelFactory.h"
#include "openmm/KernelFactory.h"
#include "openmm/internal/ContextImpl.h"
#include "openmm/internal/windowsExport.h"
#include "openmm/cuda/CudaContext.h"
#include "openmm/cuda/CudaPlatform.h"

using namespace OpenMM;
using namespace OpenMMMPC;

namespace {

class CudaMPCKernelFactory : public KernelFactory {
public:
    KernelImpl* createKernelImpl(std::string name, const Platform& platform, ContextImpl& context) const override {
        CudaPlatform::PlatformData& data = *static_cast<CudaPlatform::PlatformData*>(context.getPlatformData());
        return createCommonKernel(name, platform, *data.contexts[0], "CudaMPCKernelFactory");
    }
};

} // namespace

extern "C" OPENMM_EXPORT void registerKernelFactories() {
    for (int i = 0; i < Platform::getNumPlatforms(); i++) {
        Platform& platform = Platform::getPlatform(i);
        if (platform.getName() == "CUDA")
            for (const std::string& name : commonKernelNames())
                platform.registerKernelFactory(name, new CudaMPCKernelFactory());
    }
}
