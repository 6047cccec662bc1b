#ifndef OPENMM_MPC_WEIGHTEDLJFORCE_PROXY_H_
#define OPENMM_MPC_WEIGHTEDLJFORCE_PROXY_H_

#include "openmm/serialization/SerializationProxy.h"

namespace OpenMMMPC {

/** XmlSerializer support for WeightedLJForce (registered when the library loads). */
class WeightedLJForceProxy : public OpenMM::SerializationProxy {
public:
    WeightedLJForceProxy();
    void serialize(const void* object, OpenMM::SerializationNode& node) const;
    void* deserialize(const OpenMM::SerializationNode& node) const;
};

} // namespace OpenMMMPC

#endif
