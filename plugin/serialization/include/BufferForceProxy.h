#ifndef OPENMM_MPC_BUFFERFORCE_PROXY_H_
#define OPENMM_MPC_BUFFERFORCE_PROXY_H_

#include "openmm/serialization/SerializationProxy.h"

namespace OpenMMMPC {

/** XmlSerializer support for BufferForce (registered when the library loads). */
class BufferForceProxy : public OpenMM::SerializationProxy {
public:
    BufferForceProxy();
    void serialize(const void* object, OpenMM::SerializationNode& node) const;
    void* deserialize(const OpenMM::SerializationNode& node) const;
};

} // namespace OpenMMMPC

#endif
