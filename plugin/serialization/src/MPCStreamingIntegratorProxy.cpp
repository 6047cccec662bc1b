#include "MPCStreamingIntegratorProxy.h"
#include "MPCStreamingIntegrator.h"
#include "openmm/OpenMMException.h"
#include "openmm/serialization/SerializationNode.h"
#include "openmm/System.h"
#include <memory>
#include <vector>

using namespace OpenMM;
using namespace OpenMMMPC;

MPCStreamingIntegratorProxy::MPCStreamingIntegratorProxy() : SerializationProxy("OpenMMMPC_MPCStreamingIntegrator") {
}

void MPCStreamingIntegratorProxy::serialize(const void* object, SerializationNode& node) const {
    const MPCStreamingIntegrator& integrator = *reinterpret_cast<const MPCStreamingIntegrator*>(object);
    node.setIntProperty("version", 2);
    node.setDoubleProperty("stepSize", integrator.getStepSize());
    node.setDoubleProperty("constraintTolerance", integrator.getConstraintTolerance());
    node.setIntProperty("integrationForceGroups", integrator.getIntegrationForceGroups());
    node.setDoubleProperty("reachMargin", integrator.getReachMargin());
    node.setBoolProperty("momentumRemoval", integrator.getMomentumRemoval());
    node.setBoolProperty("debugChecks", integrator.getDebugChecks());
    node.setBoolProperty("foreignForcesOnSolute", integrator.getForeignForcesOnSolute());
    if (integrator.hasSoluteSystem()) {
        SerializationNode& solute = node.createChildNode("SoluteSystem");
        solute.createChildNode("System", &integrator.getSoluteSystem());
        SerializationNode& particles = solute.createChildNode("Particles");
        for (int i : integrator.getSoluteSystemParticles())
            particles.createChildNode("Particle").setIntProperty("index", i);
    }
}

void* MPCStreamingIntegratorProxy::deserialize(const SerializationNode& node) const {
    const int version = node.getIntProperty("version");
    if (version < 1 || version > 2)
        throw OpenMMException("Unsupported version number");
    std::unique_ptr<MPCStreamingIntegrator> integrator(new MPCStreamingIntegrator(node.getDoubleProperty("stepSize")));
    integrator->setConstraintTolerance(node.getDoubleProperty("constraintTolerance"));
    integrator->setIntegrationForceGroups(node.getIntProperty("integrationForceGroups", 0xFFFFFFFF));
    integrator->setReachMargin(node.getDoubleProperty("reachMargin"));
    integrator->setMomentumRemoval(node.getBoolProperty("momentumRemoval"));
    integrator->setDebugChecks(node.getBoolProperty("debugChecks", false));
    integrator->setForeignForcesOnSolute(node.getBoolProperty("foreignForcesOnSolute", false));
    if (version >= 2)
        for (const SerializationNode& child : node.getChildren())
            if (child.getName() == "SoluteSystem") {
                std::unique_ptr<System> system(child.getChildNode("System").decodeObject<System>());
                std::vector<int> particles;
                for (const SerializationNode& particle : child.getChildNode("Particles").getChildren())
                    particles.push_back(particle.getIntProperty("index"));
                integrator->setSoluteSystem(*system, particles);
            }
    return integrator.release();
}
