#include "MPCStreamingIntegratorProxy.h"
#include "MPCStreamingIntegrator.h"
#include "openmm/OpenMMException.h"
#include "openmm/serialization/SerializationNode.h"
#include <memory>

using namespace OpenMM;
using namespace OpenMMMPC;

MPCStreamingIntegratorProxy::MPCStreamingIntegratorProxy() : SerializationProxy("OpenMMMPC_MPCStreamingIntegrator") {
}

void MPCStreamingIntegratorProxy::serialize(const void* object, SerializationNode& node) const {
    const MPCStreamingIntegrator& integrator = *reinterpret_cast<const MPCStreamingIntegrator*>(object);
    node.setIntProperty("version", 1);
    node.setDoubleProperty("stepSize", integrator.getStepSize());
    node.setDoubleProperty("constraintTolerance", integrator.getConstraintTolerance());
    node.setIntProperty("integrationForceGroups", integrator.getIntegrationForceGroups());
    node.setDoubleProperty("reachMargin", integrator.getReachMargin());
    node.setBoolProperty("momentumRemoval", integrator.getMomentumRemoval());
    node.setBoolProperty("debugChecks", integrator.getDebugChecks());
    node.setBoolProperty("foreignForcesOnSolute", integrator.getForeignForcesOnSolute());
}

void* MPCStreamingIntegratorProxy::deserialize(const SerializationNode& node) const {
    if (node.getIntProperty("version") != 1)
        throw OpenMMException("Unsupported version number");
    std::unique_ptr<MPCStreamingIntegrator> integrator(new MPCStreamingIntegrator(node.getDoubleProperty("stepSize")));
    integrator->setConstraintTolerance(node.getDoubleProperty("constraintTolerance"));
    integrator->setIntegrationForceGroups(node.getIntProperty("integrationForceGroups", 0xFFFFFFFF));
    integrator->setReachMargin(node.getDoubleProperty("reachMargin"));
    integrator->setMomentumRemoval(node.getBoolProperty("momentumRemoval"));
    integrator->setDebugChecks(node.getBoolProperty("debugChecks", false));
    integrator->setForeignForcesOnSolute(node.getBoolProperty("foreignForcesOnSolute", false));
    return integrator.release();
}
