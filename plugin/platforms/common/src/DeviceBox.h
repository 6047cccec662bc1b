#ifndef OPENMM_MPC_DEVICE_BOX_H_
#define OPENMM_MPC_DEVICE_BOX_H_

// The periodic box as the device kernels of the forces read it: from the ComputeContext, at every launch.

#include "openmm/OpenMMException.h"
#include "openmm/common/ComputeContext.h"
#include <string>

namespace OpenMMMPC {

/** The edges of the ComputeContext's periodic box (nm); throws, naming ``who``, unless it is rectangular. */
inline void rectangularBox(OpenMM::ComputeContext& cc, double box[3], const std::string& who) {
    OpenMM::Vec3 a, b, c;
    cc.getPeriodicBoxVectors(a, b, c);
    if (cc.getBoxIsTriclinic())
        throw OpenMM::OpenMMException(who + ": only rectangular periodic boxes are supported");
    box[0] = a[0];
    box[1] = b[1];
    box[2] = c[2];
}

} // namespace OpenMMMPC

#endif
