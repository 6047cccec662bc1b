#include "WeightedLJForceProxy.h"
#include "WeightedLJForce.h"
#include "ProxyHelpers.h"
#include <memory>

using namespace OpenMM;
using namespace OpenMMMPC;

WeightedLJForceProxy::WeightedLJForceProxy() : SerializationProxy("OpenMMMPC_WeightedLJForce") {
}

void WeightedLJForceProxy::serialize(const void* object, SerializationNode& node) const {
    const WeightedLJForce& force = *reinterpret_cast<const WeightedLJForce*>(object);
    writeCommon(force, node);
    node.setDoubleProperty("sigma", force.getSigma());
    node.setDoubleProperty("epsilon", force.getEpsilon());
    node.setDoubleProperty("cutoff", force.getCutoff());
    node.setDoubleProperty("skin", force.getSkin());
    node.setDoubleProperty("capDistance", force.getCapDistance());
    node.setIntProperty("numThreads", force.getNumThreads());
    writeWeightSource(force, node);
}

void* WeightedLJForceProxy::deserialize(const SerializationNode& node) const {
    checkVersion(node);
    std::unique_ptr<WeightedLJForce> force(new WeightedLJForce(node.getDoubleProperty("sigma"), node.getDoubleProperty("epsilon"),
                                                               node.getDoubleProperty("cutoff"), node.getDoubleProperty("skin")));
    readCommon(*force, node);
    force->setNumThreads(node.getIntProperty("numThreads", 0));
    force->setCapDistance(node.getDoubleProperty("capDistance", 0.0));
    readWeightSource(*force, node);
    return force.release();
}
