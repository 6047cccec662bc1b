#ifndef OPENMM_MPC_KERNEL_ARGS_H_
#define OPENMM_MPC_KERNEL_ARGS_H_

// Setting a ComputeKernel's arguments by position, the same code for its first launch and the later ones.

#include "openmm/common/ComputeKernel.h"
#include <type_traits>

namespace OpenMMMPC {

/** addArg the first time a kernel is launched, setArg after: arguments are set by position each call. */
class Args {
public:
    Args(OpenMM::ComputeKernel& kernel, bool add) : kernel(kernel), add(add) {}
    template <class T, class = typename std::enable_if<std::is_arithmetic<T>::value>::type>
    Args& operator()(T value) { // numbers only: an array must bind to the OpenMM::ArrayInterface& overload, not be copied
        if (add)
            kernel->addArg(value);
        else
            kernel->setArg(index, value);
        index++;
        return *this;
    }
    Args& operator()(OpenMM::ArrayInterface& array) {
        if (add)
            kernel->addArg(array);
        else
            kernel->setArg(index, array);
        index++;
        return *this;
    }
private:
    OpenMM::ComputeKernel& kernel;
    bool add;
    int index = 0;
};

} // namespace OpenMMMPC

#endif
