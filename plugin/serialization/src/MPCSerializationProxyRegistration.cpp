// Registers the proxies when the library is loaded, as OpenMM's own plugins do, so that
// XmlSerializer knows the forces in C++ programs as well as in Python.

#include "MPCSerialization.h"
#include "BufferForce.h"
#include "BufferForceProxy.h"
#include "MPCCollisionForce.h"
#include "MPCCollisionForceProxy.h"
#include "MPCStreamingIntegrator.h"
#include "MPCStreamingIntegratorProxy.h"
#include "WeightedLJForce.h"
#include "WeightedLJForceProxy.h"
#include "openmm/serialization/SerializationProxy.h"
#include <mutex>

using namespace OpenMM;

void OpenMMMPC::registerSerializationProxies() {
    static std::once_flag registered;
    std::call_once(registered, [] {
        SerializationProxy::registerProxy(typeid(MPCCollisionForce), new MPCCollisionForceProxy());
        SerializationProxy::registerProxy(typeid(BufferForce), new BufferForceProxy());
        SerializationProxy::registerProxy(typeid(WeightedLJForce), new WeightedLJForceProxy());
        SerializationProxy::registerProxy(typeid(MPCStreamingIntegrator), new MPCStreamingIntegratorProxy());
    });
}

extern "C" void __attribute__((constructor)) registerOpenMMMPCSerializationProxies() {
    OpenMMMPC::registerSerializationProxies();
}
