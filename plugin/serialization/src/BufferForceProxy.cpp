#include "BufferForceProxy.h"
#include "BufferForce.h"
#include "ProxyHelpers.h"
#include <memory>

using namespace OpenMM;
using namespace OpenMMMPC;

BufferForceProxy::BufferForceProxy() : SerializationProxy("OpenMMMPC_BufferForce") {
}

void BufferForceProxy::serialize(const void* object, SerializationNode& node) const {
    const BufferForce& force = *reinterpret_cast<const BufferForce*>(object);
    writeCommon(force, node);
    writeRegion(force, node);
    writeArray(node, "Table", force.getTable());
    if (force.getRemoveNetForce()) // written only when set, so files of earlier versions read alike
        node.setBoolProperty("removeNetForce", true);
}

void* BufferForceProxy::deserialize(const SerializationNode& node) const {
    checkVersion(node);
    std::unique_ptr<BufferForce> force(new BufferForce(readArray(node, "Table"), node.getDoubleProperty("center"),
                                                       node.getDoubleProperty("atomisticWidth"),
                                                       node.getDoubleProperty("bufferWidth")));
    readRegion(*force, node);
    force->setRemoveNetForce(node.getBoolProperty("removeNetForce", false));
    readCommon(*force, node);
    return force.release();
}
