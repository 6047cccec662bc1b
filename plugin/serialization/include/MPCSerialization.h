#ifndef OPENMM_MPC_SERIALIZATION_H_
#define OPENMM_MPC_SERIALIZATION_H_

namespace OpenMMMPC {

/**
 * Registers the XmlSerializer proxies of MPCCollisionForce, BufferForce, WeightedLJForce and
 * MPCStreamingIntegrator. A
 * static initializer of the library calls it when the library is loaded, as OpenMM's plugins do;
 * calling it again does nothing.
 */
void registerSerializationProxies();

} // namespace OpenMMMPC

#endif
