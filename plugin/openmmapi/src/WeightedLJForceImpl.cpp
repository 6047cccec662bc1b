#include "internal/WeightedLJForceImpl.h"
#include "internal/ImplUtilities.h"
#include "MPCKernels.h"
#include "openmm/OpenMMException.h"
#include <algorithm>

using namespace OpenMM;
using namespace OpenMMMPC;
using std::vector;

void WeightedLJForceImpl::initialize(ContextImpl& context) {
    numParticles = context.getSystem().getNumParticles();
    chooseKernel(context, CalcWeightedLJForceKernel::Name());
    if (onDevice) {
        deviceKernel.getAs<CalcWeightedLJForceKernel>().initialize(context.getSystem(), owner.getSigma(), owner.getEpsilon(),
                                                                   owner.getCutoff(), owner.getCapDistance());
        copyParameters();
        copySolute();
        return;
    }
    copyParameters();
    const int threads = resolveThreads(context, owner.getNumThreads());
    numThreads = threads;
    // On the Reference platform the list is rebuilt at every evaluation (skin 0): the forces then
    // depend on the current positions only, so a restart from a checkpoint is bit-identical.
    const double skin = context.getPlatform().getName() == "Reference" ? 0.0 : owner.getSkin();
    kernel.reset(new WeightedLJKernel(owner.getSigma(), owner.getEpsilon(), owner.getCutoff(), skin, threads));
    kernel->setCapDistance(owner.getCapDistance());
    soluteKernel.reset(new SoluteLJKernel(owner.getSigma(), owner.getEpsilon(), owner.getCutoff(), owner.getCapDistance(),
                                          threads));
    copySolute();
    // The streaming integrator's subset has its own list, so that a getState() over all particles
    // between its steps does not invalidate it (nor it the full one).
    subsetKernel.reset(new WeightedLJKernel(owner.getSigma(), owner.getEpsilon(), owner.getCutoff(), skin, threads));
    subsetKernel->setCapDistance(owner.getCapDistance());
    virial.assign(9, 0.0);
}

void WeightedLJForceImpl::checkBox(ContextImpl& context, double box[3]) const {
    orthorhombicBox(context, box, "WeightedLJForce");
    if (owner.getCutoff() > 0.5 * std::min(box[0], std::min(box[1], box[2])))
        throw OpenMMException("WeightedLJForce: the cutoff must not exceed half the smallest box length");
}

const vector<double>& WeightedLJForceImpl::getVirial() const {
    if (onDevice)
        throw OpenMMException("WeightedLJForce: getLastVirial is computed on the Reference and CPU platforms only, not by "
                              "the device kernel");
    return virial;
}

std::string WeightedLJForceImpl::describeKernel() const {
    if (onDevice)
        return describeDeviceKernel();
    return "host code (CPU LJ kernel, " + std::to_string(numThreads) + " thread" + (numThreads == 1 ? "" : "s") + ")";
}

double WeightedLJForceImpl::computeForce(ContextImpl& context, const vector<Vec3>& positions, vector<Vec3>& forces) {
    double box[3];
    checkBox(context, box);
    if (fromGeometry) {
        weights.resize(positions.size());
        for (size_t i = 0; i < positions.size(); i++) {
            const double r[3] = {positions[i][0], positions[i][1], positions[i][2]};
            weights[i] = geometry.weight(r, box);
        }
    }
    std::fill(forces.begin(), forces.end(), Vec3());
    std::fill(virial.begin(), virial.end(), 0.0);
    if (soluteKernel->getNumSolute() == 0)
        return kernel->compute(positions, weights, Vec3(box[0], box[1], box[2]), forces, virial.data());
    // The solute takes no part in the solvent's pairs (w = 0 there: not listed, no cost); its own
    // pairs with the solvent, by LB mixing weighted by the solvent's w, come from the solute kernel.
    for (int i : soluteKernel->getIndices())
        weights[i] = 0.0;
    double energy = kernel->compute(positions, weights, Vec3(box[0], box[1], box[2]), forces, virial.data());
    return energy + soluteKernel->compute(positions, weights, isSolute, box, forces, virial.data());
}

void WeightedLJForceImpl::copySolute() {
    const vector<int>& indices = owner.getSoluteIndices();
    for (int i : indices)
        if (i >= numParticles)
            throw OpenMMException("WeightedLJForce: a solute index is not a particle of the System");
    if (onDevice) {
        deviceKernel.getAs<CalcWeightedLJForceKernel>().setSolute(indices, owner.getSoluteSigmas(), owner.getSoluteEpsilons());
        return;
    }
    isSolute.assign(numParticles, 0);
    for (int i : indices)
        isSolute[i] = 1;
    subsetSoluteStale = true;
    soluteKernel->setSolute(indices, owner.getSoluteSigmas(), owner.getSoluteEpsilons());
}

vector<int> WeightedLJForceImpl::soluteParticles() const {
    vector<int> indices = owner.getSoluteIndices();
    std::sort(indices.begin(), indices.end());
    return indices;
}

void WeightedLJForceImpl::computeOnSubset(ContextImpl& context, const vector<int>& indices, const vector<Vec3>& positions,
                                          vector<Vec3>& forces, bool subsetChanged) {
    double box[3];
    checkBox(context, box);
    const bool withSolute = soluteKernel->getNumSolute() > 0;
    if (subsetChanged || (withSolute && subsetSoluteStale)) { // the list's indices would be stale
        subsetKernel->forceRebuild();
        subsetSoluteStale = false;
        if (withSolute) { // the solute's positions in the subset, which holds every solute particle
            subsetIsSolute.resize(indices.size());
            vector<int> soluteSlots;
            for (size_t j = 0; j < indices.size(); j++) {
                subsetIsSolute[j] = isSolute[indices[j]];
                if (subsetIsSolute[j])
                    soluteSlots.push_back((int) j);
            }
            if (soluteSlots.size() != owner.getSoluteIndices().size())
                throw OpenMMException("WeightedLJForce: a solute particle is missing from the integrator's subset");
            if (!subsetSoluteKernel)
                subsetSoluteKernel.reset(new SoluteLJKernel(owner.getSigma(), owner.getEpsilon(), owner.getCutoff(),
                                                            owner.getCapDistance(), numThreads));
            subsetSoluteKernel->setSolute(soluteSlots, owner.getSoluteSigmas(), owner.getSoluteEpsilons());
        }
    }
    subsetWeights.resize(positions.size());
    subsetKernel->forEachRange((int) positions.size(), [&](int begin, int end) {
        for (int i = begin; i < end; i++) {
            const double r[3] = {positions[i][0], positions[i][1], positions[i][2]};
            subsetWeights[i] = withSolute && subsetIsSolute[i] ? 0.0 : geometry.weight(r, box);
        }
    });
    forces.assign(positions.size(), Vec3());
    std::fill(virial.begin(), virial.end(), 0.0);
    subsetKernel->compute(positions, subsetWeights, Vec3(box[0], box[1], box[2]), forces, virial.data());
    if (withSolute) // as computeForce: the solute's pairs with the solvent, weighted by the solvent's w
        subsetSoluteKernel->compute(positions, subsetWeights, subsetIsSolute, box, forces, virial.data());
}

void WeightedLJForceImpl::copyParameters() {
    fromGeometry = owner.usesGeometry();
    geometry = geometryOf(owner);
    if (!fromGeometry) {
        checkWeights(owner.getParticleWeights(), numParticles, "WeightedLJForce");
        weights = owner.getParticleWeights();
    }
    if (onDevice)
        deviceKernel.getAs<CalcWeightedLJForceKernel>().setWeights(fromGeometry, geometry, weights);
}
