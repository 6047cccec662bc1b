#ifndef OPENMM_MPC_STREAMING_INTEGRATOR_PROXY_H_
#define OPENMM_MPC_STREAMING_INTEGRATOR_PROXY_H_

#include "openmm/serialization/SerializationProxy.h"

namespace OpenMMMPC {

/** XmlSerializer support for MPCStreamingIntegrator (registered when the library loads). */
class MPCStreamingIntegratorProxy : public OpenMM::SerializationProxy {
public:
    MPCStreamingIntegratorProxy();
    void serialize(const void* object, OpenMM::SerializationNode& node) const;
    void* deserialize(const OpenMM::SerializationNode& node) const;
};

} // namespace OpenMMMPC

#endif
