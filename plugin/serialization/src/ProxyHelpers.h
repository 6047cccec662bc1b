#ifndef OPENMM_MPC_PROXY_HELPERS_H_
#define OPENMM_MPC_PROXY_HELPERS_H_

// The parts of the XML that the three proxies write alike.

#include "WeightSource.h"
#include "openmm/Force.h"
#include "openmm/OpenMMException.h"
#include "openmm/serialization/SerializationNode.h"
#include <string>
#include <vector>

namespace OpenMMMPC {

inline void writeArray(OpenMM::SerializationNode& parent, const std::string& name, const std::vector<double>& values) {
    OpenMM::SerializationNode& node = parent.createChildNode(name);
    for (double v : values)
        node.createChildNode("Value").setDoubleProperty("v", v);
}

inline std::vector<double> readArray(const OpenMM::SerializationNode& parent, const std::string& name) {
    std::vector<double> values;
    for (const OpenMM::SerializationNode& child : parent.getChildNode(name).getChildren())
        values.push_back(child.getDoubleProperty("v"));
    return values;
}

/** The version, force group and name every proxy writes first. */
inline void writeCommon(const OpenMM::Force& force, OpenMM::SerializationNode& node) {
    node.setIntProperty("version", 1);
    node.setIntProperty("forceGroup", force.getForceGroup());
    node.setStringProperty("name", force.getName());
}

inline void checkVersion(const OpenMM::SerializationNode& node) {
    if (node.getIntProperty("version") != 1)
        throw OpenMM::OpenMMException("Unsupported version number");
}

inline void readCommon(OpenMM::Force& force, const OpenMM::SerializationNode& node) {
    force.setForceGroup(node.getIntProperty("forceGroup", 0));
    force.setName(node.getStringProperty("name", force.getName()));
}

/** The region: a slab's center, atomisticWidth, bufferWidth; a sphere adds sphere = true, its radius and
 *  centerY, centerZ (center is its x). Files without "sphere" (written before spheres) hold a slab. */
inline void writeRegion(const RegionSource& source, OpenMM::SerializationNode& node) {
    node.setDoubleProperty("center", source.getSlabCenter());
    node.setDoubleProperty("atomisticWidth", source.getAtomisticWidth());
    node.setDoubleProperty("bufferWidth", source.getBufferWidth());
    if (source.usesSphereGeometry()) {
        const std::vector<double> center = source.getSphereCenter();
        node.setBoolProperty("sphere", true);
        node.setDoubleProperty("centerY", center[1]);
        node.setDoubleProperty("centerZ", center[2]);
        node.setDoubleProperty("radius", source.getAtomisticRadius());
    }
}

/** ``Source``: the class whose setters to call (WeightSource's leave per-particle mode). */
template <class Source>
inline void readRegion(Source& source, const OpenMM::SerializationNode& node) {
    if (node.getBoolProperty("sphere", false))
        source.setSphereGeometry(node.getDoubleProperty("center"), node.getDoubleProperty("centerY"),
                                 node.getDoubleProperty("centerZ"), node.getDoubleProperty("radius"),
                                 node.getDoubleProperty("bufferWidth"));
    else
        source.setSlabGeometry(node.getDoubleProperty("center"), node.getDoubleProperty("atomisticWidth"),
                               node.getDoubleProperty("bufferWidth"));
}

/** "slab": w from the region (its name from before spheres), else the per-particle weights. */
inline void writeWeightSource(const WeightSource& source, OpenMM::SerializationNode& node) {
    node.setBoolProperty("slab", source.usesGeometry());
    writeRegion(source, node);
    writeArray(node, "ParticleWeights", source.getParticleWeights());
}

inline void readWeightSource(WeightSource& source, const OpenMM::SerializationNode& node) {
    readRegion(source, node);
    if (!node.getBoolProperty("slab"))
        source.setParticleWeights(readArray(node, "ParticleWeights"));
}

} // namespace OpenMMMPC

#endif
