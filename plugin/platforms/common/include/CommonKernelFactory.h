#ifndef OPENMM_MPC_COMMON_KERNEL_FACTORY_H_
#define OPENMM_MPC_COMMON_KERNEL_FACTORY_H_

// The common-compute kernels by name: what each platform's factory (platforms/opencl, platforms/cuda)
// registers and creates, given its own ComputeContext.

#include "openmm/KernelImpl.h"
#include "openmm/Platform.h"
#include "openmm/common/ComputeContext.h"
#include <string>
#include <vector>

namespace OpenMMMPC {

/** The names of the kernels platforms/common provides (MPCKernels.h). */
const std::vector<std::string>& commonKernelNames();

/** The common kernel ``name`` working on ``cc``; throws (naming ``factory``) for any other name. */
OpenMM::KernelImpl* createCommonKernel(const std::string& name, const OpenMM::Platform& platform,
                                       OpenMM::ComputeContext& cc, const std::string& factory);

} // namespace OpenMMMPC

#endif
