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
    // The solute (absent in files written before it): one child per particle, its index, sigma, epsilon.
    SerializationNode& solute = node.createChildNode("SoluteParticles");
    for (size_t k = 0; k < force.getSoluteIndices().size(); k++)
        solute.createChildNode("Particle")
            .setIntProperty("index", force.getSoluteIndices()[k])
            .setDoubleProperty("sigma", force.getSoluteSigmas()[k])
            .setDoubleProperty("epsilon", force.getSoluteEpsilons()[k]);
}

void* WeightedLJForceProxy::deserialize(const SerializationNode& node) const {
    checkVersion(node);
    std::unique_ptr<WeightedLJForce> force(new WeightedLJForce(node.getDoubleProperty("sigma"), node.getDoubleProperty("epsilon"),
                                                               node.getDoubleProperty("cutoff"), node.getDoubleProperty("skin")));
    readCommon(*force, node);
    force->setNumThreads(node.getIntProperty("numThreads", 0));
    force->setCapDistance(node.getDoubleProperty("capDistance", 0.0));
    readWeightSource(*force, node);
    for (const SerializationNode& child : node.getChildren())
        if (child.getName() == "SoluteParticles") {
            std::vector<int> indices;
            std::vector<double> sigmas, epsilons;
            for (const SerializationNode& particle : child.getChildren()) {
                indices.push_back(particle.getIntProperty("index"));
                sigmas.push_back(particle.getDoubleProperty("sigma"));
                epsilons.push_back(particle.getDoubleProperty("epsilon"));
            }
            force->setSoluteParticles(indices, sigmas, epsilons);
        }
    return force.release();
}
