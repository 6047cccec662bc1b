#include "MPCForces.h"
#include "openmm/serialization/SerializationNode.h"
#include "openmm/serialization/SerializationProxy.h"
#include <string>

using namespace OpenMM;
using namespace OpenMMMPC;
using std::vector;

namespace {

void writeArray(SerializationNode& parent, const std::string& name, const vector<double>& values) {
    SerializationNode& node = parent.createChildNode(name);
    for (double v : values)
        node.createChildNode("Value").setDoubleProperty("v", v);
}

vector<double> readArray(const SerializationNode& parent, const std::string& name) {
    vector<double> values;
    for (const SerializationNode& child : parent.getChildNode(name).getChildren())
        values.push_back(child.getDoubleProperty("v"));
    return values;
}

void writeCommon(const Force& force, SerializationNode& node) {
    node.setIntProperty("forceGroup", force.getForceGroup());
    node.setStringProperty("name", force.getName());
}

void readCommon(Force& force, const SerializationNode& node) {
    force.setForceGroup(node.getIntProperty("forceGroup", 0));
    force.setName(node.getStringProperty("name", force.getName()));
}

void writeWeightSource(const WeightSource& source, SerializationNode& node) {
    node.setBoolProperty("slab", source.usesSlabGeometry());
    node.setDoubleProperty("center", source.getSlabCenter());
    node.setDoubleProperty("atomisticWidth", source.getAtomisticWidth());
    node.setDoubleProperty("bufferWidth", source.getBufferWidth());
    writeArray(node, "ParticleWeights", source.getParticleWeights());
}

void readWeightSource(WeightSource& source, const SerializationNode& node) {
    source.setSlabGeometry(node.getDoubleProperty("center"), node.getDoubleProperty("atomisticWidth"),
                           node.getDoubleProperty("bufferWidth"));
    if (!node.getBoolProperty("slab"))
        source.setParticleWeights(readArray(node, "ParticleWeights"));
}

class MPCCollisionForceProxy : public SerializationProxy {
public:
    MPCCollisionForceProxy() : SerializationProxy("OpenMMMPC_MPCCollisionForce") {}
    void serialize(const void* object, SerializationNode& node) const {
        node.setIntProperty("version", 1);
        const MPCCollisionForce& force = *reinterpret_cast<const MPCCollisionForce*>(object);
        writeCommon(force, node);
        node.setDoubleProperty("cellSize", force.getCellSize());
        node.setIntProperty("collisionInterval", force.getCollisionInterval());
        node.setDoubleProperty("rotationAngle", force.getRotationAngle());
        node.setStringProperty("seed", std::to_string(force.getSeed()));
        node.setBoolProperty("thermostat", force.getThermostatEnabled());
        node.setDoubleProperty("temperature", force.getThermostatTemperature());
        node.setBoolProperty("thermostatBufferCells", force.getThermostatBufferCells());
        node.setBoolProperty("thermostatAtomisticCells", force.getThermostatAtomisticCells());
        node.setIntProperty("thermostatPasses", force.getThermostatPasses());
        node.setIntProperty("numThreads", force.getNumThreads());
        writeWeightSource(force, node);
    }
    void* deserialize(const SerializationNode& node) const {
        if (node.getIntProperty("version") != 1)
            throw OpenMMException("Unsupported version number");
        MPCCollisionForce* force = new MPCCollisionForce(node.getDoubleProperty("cellSize"), node.getIntProperty("collisionInterval"),
                                                         node.getDoubleProperty("rotationAngle"),
                                                         std::stoull(node.getStringProperty("seed")));
        try {
            readCommon(*force, node);
            force->setThermostat(node.getBoolProperty("thermostat"), node.getDoubleProperty("temperature"));
            force->setThermostatBufferCells(node.getBoolProperty("thermostatBufferCells", false));
            force->setThermostatAtomisticCells(node.getBoolProperty("thermostatAtomisticCells", false));
            force->setThermostatPasses(node.getIntProperty("thermostatPasses", 0));
            force->setNumThreads(node.getIntProperty("numThreads", 0));
            readWeightSource(*force, node);
        }
        catch (...) {
            delete force;
            throw;
        }
        return force;
    }
};

class BufferForceProxy : public SerializationProxy {
public:
    BufferForceProxy() : SerializationProxy("OpenMMMPC_BufferForce") {}
    void serialize(const void* object, SerializationNode& node) const {
        node.setIntProperty("version", 1);
        const BufferForce& force = *reinterpret_cast<const BufferForce*>(object);
        writeCommon(force, node);
        node.setDoubleProperty("center", force.getSlabCenter());
        node.setDoubleProperty("atomisticWidth", force.getAtomisticWidth());
        node.setDoubleProperty("bufferWidth", force.getBufferWidth());
        writeArray(node, "Table", force.getTable());
    }
    void* deserialize(const SerializationNode& node) const {
        if (node.getIntProperty("version") != 1)
            throw OpenMMException("Unsupported version number");
        BufferForce* force = new BufferForce(readArray(node, "Table"), node.getDoubleProperty("center"),
                                             node.getDoubleProperty("atomisticWidth"), node.getDoubleProperty("bufferWidth"));
        readCommon(*force, node);
        return force;
    }
};

class WeightedLJForceProxy : public SerializationProxy {
public:
    WeightedLJForceProxy() : SerializationProxy("OpenMMMPC_WeightedLJForce") {}
    void serialize(const void* object, SerializationNode& node) const {
        node.setIntProperty("version", 1);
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
    void* deserialize(const SerializationNode& node) const {
        if (node.getIntProperty("version") != 1)
            throw OpenMMException("Unsupported version number");
        WeightedLJForce* force = new WeightedLJForce(node.getDoubleProperty("sigma"), node.getDoubleProperty("epsilon"),
                                                     node.getDoubleProperty("cutoff"), node.getDoubleProperty("skin"));
        try {
            readCommon(*force, node);
            force->setNumThreads(node.getIntProperty("numThreads", 0));
            force->setCapDistance(node.getDoubleProperty("capDistance", 0.0));
            readWeightSource(*force, node);
        }
        catch (...) {
            delete force;
            throw;
        }
        return force;
    }
};

} // namespace

void OpenMMMPC::registerSerializationProxies() {
    static bool registered = false;
    if (registered)
        return;
    registered = true;
    SerializationProxy::registerProxy(typeid(MPCCollisionForce), new MPCCollisionForceProxy());
    SerializationProxy::registerProxy(typeid(BufferForce), new BufferForceProxy());
    SerializationProxy::registerProxy(typeid(WeightedLJForce), new WeightedLJForceProxy());
}
