#ifndef OPENMM_MPC_COMMON_KERNEL_SOURCES_H_
#define OPENMM_MPC_COMMON_KERNEL_SOURCES_H_

// The device kernels' sources, src/kernels/*.cc, one string per file: the definitions are generated
// at build time (setup.py, plugin/platforms/embed_kernels.py), as OpenMM's CMake does for its own kernels.

#include <string>

namespace OpenMMMPC {

struct CommonMPCKernelSources {
    static const std::string region;
    static const std::string philox;
    static const std::string cells;
    static const std::string mpcCollision;
    static const std::string bufferForce;
    static const std::string weightedLJ;
};

} // namespace OpenMMMPC

#endif
