#include "CommonWeightedLJForceKernel.h"
#include "CommonMPCKernelSources.h"
#include "DeviceBox.h"
#include "KernelArgs.h"
#include "openmm/OpenMMException.h"
#include "openmm/common/ComputeForceInfo.h"
#include "openmm/common/ContextSelector.h"
#include <algorithm>
#include <cmath>
#include <map>

using namespace OpenMM;
using namespace OpenMMMPC;
using std::vector;

namespace {
const int LJ_TILE = 32; // ljForce's work-group size, as kernels/weightedLJ.cc defines it
}

template <class T>
void CommonCalcWeightedLJForceKernel::upload(ComputeArray& array, const vector<double>& values) {
    array.upload(vector<T>(values.begin(), values.end()));
}

void CommonCalcWeightedLJForceKernel::initialize(const System& system, double sigmaValue, double epsilonValue,
                                                 double cutoffValue, double capValue) {
    ContextSelector selector(cc);
    sigma = sigmaValue;
    epsilon = epsilonValue;
    cutoff = cutoffValue;
    capDistance = capValue;
    numAtoms = cc.getNumAtoms();
    // The precision of OpenMM's own nonbonded forces: float unless the Context is in double precision
    // (mixed precision, too, computes forces in float).
    doubleArithmetic = cc.getUseDoublePrecision();
    const int realSize = doubleArithmetic ? sizeof(double) : sizeof(float);
    const int size = std::max(1, numAtoms);
    particleWeights.initialize(cc, size, realSize, "ljParticleWeights");
    pairType.initialize<int>(cc, size, "ljPairType");
    pairType.upload(vector<int>(size, 0));
    pairConstants.initialize(cc, 8, realSize, "ljPairConstants");
    weightOfAtom.initialize(cc, size, realSize, "ljWeightOfAtom");
    position.initialize(cc, 3 * size, realSize, "ljPosition");
    cellOfAtom.initialize<unsigned int>(cc, size, "ljCellOfAtom");
    members.initialize<int>(cc, size, "ljMembers");
    slotData.initialize(cc, 4 * size, realSize, "ljSlotData");
    slotType.initialize<int>(cc, size, "ljSlotType");
    cellCount.initialize<int>(cc, 1, "ljCellCount");
    cellStart.initialize<int>(cc, 1, "ljCellStart");
    setSolute({}, {}, {});
    blockSize = std::min(128, cc.getMaxThreadBlockSize());
    const int scanSize = std::min(256, cc.getMaxThreadBlockSize());
    std::map<std::string, std::string> defines;
    defines["COLL_REAL"] = doubleArithmetic ? "double" : "float";
    defines["SCAN_SIZE"] = std::to_string(scanSize);
    defines["PADDED_NUM_ATOMS"] = std::to_string(cc.getPaddedNumAtoms());
    if (cc.getUseMixedPrecision())
        defines["MPC_MIXED_POSITIONS"] = "1";
    ComputeProgram program = cc.compileProgram(CommonMPCKernelSources::region + CommonMPCKernelSources::cells +
                                               CommonMPCKernelSources::weightedLJ, defines);
    binKernel = program->createKernel("ljBin");
    startsKernel = program->createKernel("mpcCellStarts");
    scatterKernel = program->createKernel("mpcScatter");
    sortKernel = program->createKernel("ljSortCells");
    gatherKernel = program->createKernel("ljGather");
    forceKernel = program->createKernel("ljForce");
    // No per-particle parameters that OpenMM would have to keep together: w and the solute's
    // constants are looked up by System index, so OpenMM may reorder atoms freely.
    cc.addForce(new ComputeForceInfo());
}

void CommonCalcWeightedLJForceKernel::appendConstants(double pairSigma, double pairEpsilon, double rcap,
                                                      vector<double>& constants) const {
    const double sig2 = pairSigma * pairSigma, rc2 = cutoff * cutoff, s6c = std::pow(sig2 / rc2, 3);
    double fcap = 0.0;
    if (rcap > 0.0) {
        const double s6 = std::pow(sig2 / (rcap * rcap), 3);
        fcap = 24.0 * pairEpsilon * (2.0 * s6 * s6 - s6) / rcap; // |F_LJ(rcap)|
    }
    const double row[8] = {sig2, 48.0 * pairEpsilon, 24.0 * pairEpsilon, 4.0 * pairEpsilon,
                           4.0 * pairEpsilon * (s6c * (s6c - 1.0)), rcap, rcap * rcap, fcap};
    constants.insert(constants.end(), row, row + 8);
}

void CommonCalcWeightedLJForceKernel::setWeights(bool geometryWeights, const RegionGeometry& region,
                                                 const vector<double>& weights) {
    ContextSelector selector(cc);
    fromGeometry = geometryWeights;
    geometry = region;
    if (!fromGeometry) {
        if ((int) weights.size() != numAtoms)
            throw OpenMMException("WeightedLJForce: the number of particle weights differs from the number of particles");
        if (doubleArithmetic)
            upload<double>(particleWeights, weights);
        else
            upload<float>(particleWeights, weights);
    }
}

void CommonCalcWeightedLJForceKernel::setSolute(const vector<int>& indices, const vector<double>& sigmas,
                                                const vector<double>& epsilons) {
    ContextSelector selector(cc);
    // Row 0: solvent with solvent; row k + 1: the k-th solute particle with the solvent (Lorentz-Berthelot,
    // the cap scaled with the pair's sigma), as SoluteLJKernel::setSolute.
    vector<double> constants;
    appendConstants(sigma, epsilon, capDistance, constants);
    vector<int> types(std::max(1, numAtoms), 0);
    for (size_t k = 0; k < indices.size(); k++) {
        const double pairSigma = 0.5 * (sigmas[k] + sigma);
        appendConstants(pairSigma, std::sqrt(epsilons[k] * epsilon), capDistance / sigma * pairSigma, constants);
        types[indices[k]] = (int) k + 1;
    }
    if (pairConstants.getSize() != constants.size())
        pairConstants.resize(constants.size());
    if (doubleArithmetic)
        upload<double>(pairConstants, constants);
    else
        upload<float>(pairConstants, constants);
    pairType.upload(types);
}

double CommonCalcWeightedLJForceKernel::execute(ContextImpl& context, bool includeForces, bool includeEnergy) {
    ContextSelector selector(cc);
    if (doubleArithmetic)
        launch<double>(includeForces, includeEnergy);
    else
        launch<float>(includeForces, includeEnergy);
    return 0.0; // the energy is in the energy buffer, which the platform sums
}

template <class T>
void CommonCalcWeightedLJForceKernel::launch(bool includeForces, bool includeEnergy) {
    double box[3];
    rectangularBox(cc, box, "WeightedLJForce");
    if (cutoff > 0.5 * std::min(box[0], std::min(box[1], box[2])))
        throw OpenMMException("WeightedLJForce: the cutoff must not exceed half the smallest box length");
    int cells[3];
    for (int k = 0; k < 3; k++)
        cells[k] = std::max(1, (int) std::floor(box[k] / cutoff)); // edge >= r_c: neighbours in the adjacent cells
    const int numCells = cells[0] * cells[1] * cells[2];
    if (cellCount.getSize() < (size_t) numCells) {
        cellCount.resize(numCells);
        cellStart.resize(numCells);
    }
    const bool add = !argsAdded;
    argsAdded = true;
    const RegionGeometry& g = geometry;
    ArrayInterface& posqCorrection = cc.getUseMixedPrecision() ? cc.getPosqCorrection() : cc.getPosq();
    Args(binKernel, add)(numAtoms)(cc.getPosq())(posqCorrection)(cc.getAtomIndexArray())(pairType)(particleWeights)
        ((int) fromGeometry)((int) g.sphere)((T) g.center[0])((T) g.center[1])((T) g.center[2])((T) g.inner)
        ((T) g.bufferWidth)((T) box[0])((T) box[1])((T) box[2])(cells[0])(cells[1])(cells[2])(weightOfAtom)(position)
        (cellOfAtom)(cellCount);
    Args(startsKernel, add)(numCells)(cellCount)(cellStart);
    Args(scatterKernel, add)(numAtoms)(cellOfAtom)(cellStart)(cellCount)(members);
    Args(sortKernel, add)(numCells)(cellStart)(cellCount)(members)(cc.getAtomIndexArray());
    Args(gatherKernel, add)(numCells)(cellStart)(cellCount)(members)(cc.getAtomIndexArray())(pairType)(weightOfAtom)
        (position)(slotData)(slotType);
    Args(forceKernel, add)(numCells)(cellStart)(cellCount)(members)(slotData)(slotType)(pairConstants)(cells[0])(cells[1])(cells[2])((T) box[0])((T) box[1])((T) box[2])
        ((T) (1 / box[0]))((T) (1 / box[1]))((T) (1 / box[2]))((T) (cutoff * cutoff))(cc.getLongForceBuffer())(cc.getEnergyBuffer())((int) includeForces)((int) includeEnergy);
    cc.clearBuffer(cellCount);
    binKernel->execute(numAtoms, blockSize);
    const int scanSize = std::min(256, cc.getMaxThreadBlockSize());
    startsKernel->execute(scanSize, scanSize);
    scatterKernel->execute(numAtoms, blockSize);
    sortKernel->execute(numCells, blockSize);
    gatherKernel->execute(numAtoms, blockSize);
    // One work group of LJ_TILE per cell, but no more work items than the energy buffer has slots (one each).
    const int groups = std::max(1, std::min(numCells, (int) (cc.getEnergyBuffer().getSize() / LJ_TILE)));
    forceKernel->execute(groups * LJ_TILE, LJ_TILE);
}

std::string CommonCalcWeightedLJForceKernel::describe() const {
    const std::string precision = cc.getUseDoublePrecision() ? "double" : cc.getUseMixedPrecision() ? "mixed" : "single";
    return "common-compute weighted LJ kernel (" + precision + " precision, " + (doubleArithmetic ? "double" : "float") +
           " arithmetic)";
}
