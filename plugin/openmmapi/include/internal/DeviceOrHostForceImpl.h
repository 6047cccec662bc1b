#ifndef OPENMM_MPC_DEVICE_OR_HOST_FORCE_IMPL_H_
#define OPENMM_MPC_DEVICE_OR_HOST_FORCE_IMPL_H_

// What WeightedLJForceImpl and BufferForceImpl share: the platform's device kernel where it has one
// (OpenCL, CUDA), else host code through CustomCPPForceImpl; and the streaming integrator's subset.

#include "internal/SubsetForceImpl.h"
#include "openmm/Kernel.h"
#include "openmm/internal/CustomCPPForceImpl.h"
#include <string>

namespace OpenMMMPC {

class DeviceOrHostForceImpl : public OpenMM::CustomCPPForceImpl, public SubsetForceImpl {
public:
    explicit DeviceOrHostForceImpl(const OpenMM::Force& owner) : CustomCPPForceImpl(owner) {}
    /** Nothing while suspended; the device kernel where there is one; else the host code (computeForce). */
    double calcForcesAndEnergy(OpenMM::ContextImpl& context, bool includeForces, bool includeEnergy, int groups);
protected:
    /** The platform's kernel ``name`` where it has one (onDevice, deviceKernel), else the host code's set-up. */
    void chooseKernel(OpenMM::ContextImpl& context, const std::string& name);
    /** The device kernel's description, for the run's log (onDevice only). */
    std::string describeDeviceKernel() const;
    bool onDevice = false;       ///< the platform has the device kernel
    OpenMM::Kernel deviceKernel; ///< that kernel (a CalcDeviceForceKernel), where onDevice
};

} // namespace OpenMMMPC

#endif
