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
    if (force.getMotionCorrectionTime() != 0.0) { // likewise
        const std::vector<double> v = force.getRegionVelocity();
        node.setDoubleProperty("motionCorrectionTime", force.getMotionCorrectionTime());
        node.setDoubleProperty("regionVelocityX", v[0]).setDoubleProperty("regionVelocityY", v[1])
            .setDoubleProperty("regionVelocityZ", v[2]);
    }
    if (!force.getMotionCorrectionTable().empty()) // likewise
        writeArray(node, "MotionCorrectionTable", force.getMotionCorrectionTable());
    if (force.getCoreReach() != 0.0) // likewise
        node.setDoubleProperty("coreReach", force.getCoreReach());
}

void* BufferForceProxy::deserialize(const SerializationNode& node) const {
    checkVersion(node);
    std::unique_ptr<BufferForce> force(new BufferForce(readArray(node, "Table"), node.getDoubleProperty("center"),
                                                       node.getDoubleProperty("atomisticWidth"),
                                                       node.getDoubleProperty("bufferWidth")));
    readRegion(*force, node);
    force->setRemoveNetForce(node.getBoolProperty("removeNetForce", false));
    force->setMotionCorrection(node.getDoubleProperty("motionCorrectionTime", 0.0),
                               node.getDoubleProperty("regionVelocityX", 0.0), node.getDoubleProperty("regionVelocityY", 0.0),
                               node.getDoubleProperty("regionVelocityZ", 0.0));
    for (const SerializationNode& child : node.getChildren())
        if (child.getName() == "MotionCorrectionTable")
            force->setMotionCorrectionTable(readArray(node, "MotionCorrectionTable"));
    force->setCoreReach(node.getDoubleProperty("coreReach", 0.0));
    readCommon(*force, node);
    return force.release();
}
