#include "internal/DeviceOrHostForceImpl.h"
#include "MPCKernels.h"
#include "openmm/Force.h"
#include "openmm/Platform.h"

using namespace OpenMM;
using namespace OpenMMMPC;

void DeviceOrHostForceImpl::chooseKernel(ContextImpl& context, const std::string& name) {
    Platform& platform = context.getPlatform();
    onDevice = platform.supportsKernels({name});
    if (onDevice)
        deviceKernel = platform.createKernel(name, context);
    else
        CustomCPPForceImpl::initialize(context);
}

double DeviceOrHostForceImpl::calcForcesAndEnergy(ContextImpl& context, bool includeForces, bool includeEnergy, int groups) {
    if (suspended)
        return 0.0;
    if (!onDevice)
        return CustomCPPForceImpl::calcForcesAndEnergy(context, includeForces, includeEnergy, groups);
    if ((groups & (1 << getOwner().getForceGroup())) == 0)
        return 0.0;
    return deviceKernel.getAs<CalcDeviceForceKernel>().execute(context, includeForces, includeEnergy);
}

std::string DeviceOrHostForceImpl::describeDeviceKernel() const {
    return deviceKernel.getAs<CalcDeviceForceKernel>().describe();
}
