#ifndef OPENMM_MPC_OPENCL_KERNEL_FACTORY_H_
#define OPENMM_MPC_OPENCL_KERNEL_FACTORY_H_

#include "openmm/KernelFactory.h"

namespace OpenMMMPC {

/** The OpenCL platform's kernels: the common-compute kernels on the Context's OpenCLContext. */
class OpenCLMPCKernelFactory : public OpenMM::KernelFactory {
public:
    OpenMM::KernelImpl* createKernelImpl(std::string name, const OpenMM::Platform& platform,
                                         OpenMM::ContextImpl& context) const override;
};

} // namespace OpenMMMPC

#endif
