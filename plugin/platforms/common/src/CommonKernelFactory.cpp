#include "CommonKernelFactory.h"
#include "CommonBufferForceKernel.h"
#include "CommonMPCKernels.h"
#include "CommonWeightedLJForceKernel.h"
#include "openmm/OpenMMException.h"

using namespace OpenMM;
using namespace OpenMMMPC;

const std::vector<std::string>& OpenMMMPC::commonKernelNames() {
    static const std::vector<std::string> names = {ApplyMPCCollisionKernel::Name(), CalcBufferForceKernel::Name(),
                                                   CalcWeightedLJForceKernel::Name()};
    return names;
}

KernelImpl* OpenMMMPC::createCommonKernel(const std::string& name, const Platform& platform, ComputeContext& cc,
                                          const std::string& factory) {
    if (name == ApplyMPCCollisionKernel::Name())
        return new CommonApplyMPCCollisionKernel(name, platform, cc);
    if (name == CalcBufferForceKernel::Name())
        return new CommonCalcBufferForceKernel(name, platform, cc);
    if (name == CalcWeightedLJForceKernel::Name())
        return new CommonCalcWeightedLJForceKernel(name, platform, cc);
    throw OpenMMException(factory + ": no kernel named " + name);
}
