#include "MPCCollisionForceProxy.h"
#include "MPCCollisionForce.h"
#include "internal/CollisionParams.h"
#include "ProxyHelpers.h"
#include <memory>
#include <string>

using namespace OpenMM;
using namespace OpenMMMPC;

MPCCollisionForceProxy::MPCCollisionForceProxy() : SerializationProxy("OpenMMMPC_MPCCollisionForce") {
}

void MPCCollisionForceProxy::serialize(const void* object, SerializationNode& node) const {
    const MPCCollisionForce& force = *reinterpret_cast<const MPCCollisionForce*>(object);
    writeCommon(force, node);
    node.setDoubleProperty("cellSize", force.getCellSize());
    node.setIntProperty("collisionInterval", force.getCollisionInterval());
    node.setDoubleProperty("rotationAngle", force.getRotationAngle());
    node.setStringProperty("seed", std::to_string(force.getSeed())); // all 64 bits: an int property has 32
    node.setBoolProperty("thermostat", force.getThermostatEnabled());
    node.setDoubleProperty("temperature", force.getThermostatTemperature());
    for (const CollisionOption& option : collisionOptions())
        node.setBoolProperty(option.name, force.getOption(option.name));
    node.setIntProperty("thermostatPasses", force.getThermostatPasses());
    node.setIntProperty("numThreads", force.getNumThreads());
    writeWeightSource(force, node);
    SerializationNode& nonColliding = node.createChildNode("NonCollidingParticles"); // absent in older files
    for (int i : force.getNonCollidingParticles())
        nonColliding.createChildNode("Particle").setIntProperty("index", i);
}

void* MPCCollisionForceProxy::deserialize(const SerializationNode& node) const {
    checkVersion(node);
    std::unique_ptr<MPCCollisionForce> force(new MPCCollisionForce(
        node.getDoubleProperty("cellSize"), node.getIntProperty("collisionInterval"), node.getDoubleProperty("rotationAngle"),
        std::stoull(node.getStringProperty("seed"))));
    readCommon(*force, node);
    force->setThermostat(node.getBoolProperty("thermostat"), node.getDoubleProperty("temperature"));
    for (const CollisionOption& option : collisionOptions())
        force->setOption(option.name, node.getBoolProperty(option.name, false));
    force->setThermostatPasses(node.getIntProperty("thermostatPasses", 0));
    force->setNumThreads(node.getIntProperty("numThreads", 0));
    readWeightSource(*force, node);
    for (const SerializationNode& child : node.getChildren())
        if (child.getName() == "NonCollidingParticles") {
            std::vector<int> indices;
            for (const SerializationNode& particle : child.getChildren())
                indices.push_back(particle.getIntProperty("index"));
            force->setNonCollidingParticles(indices);
        }
    return force.release();
}
