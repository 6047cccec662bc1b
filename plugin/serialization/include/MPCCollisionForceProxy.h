#ifndef OPENMM_MPC_MPCCOLLISIONFORCE_PROXY_H_
#define OPENMM_MPC_MPCCOLLISIONFORCE_PROXY_H_

#include "openmm/serialization/SerializationProxy.h"

namespace OpenMMMPC {

/** XmlSerializer support for MPCCollisionForce (registered when the library loads). */
class MPCCollisionForceProxy : public OpenMM::SerializationProxy {
public:
    MPCCollisionForceProxy();
    void serialize(const void* object, OpenMM::SerializationNode& node) const;
    void* deserialize(const OpenMM::SerializationNode& node) const;
};

} // namespace OpenMMMPC

#endif
