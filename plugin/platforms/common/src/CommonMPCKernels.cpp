#include "CommonMPCKernels.h"
#include "CommonMPCKernelSources.h"
#include "KernelArgs.h"
#include "Philox.h"
#include "openmm/OpenMMException.h"
#include "openmm/common/ContextSelector.h"
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <map>

using namespace OpenMM;
using namespace OpenMMMPC;
using std::vector;

namespace {

const int NUM_STATS = 6; // the four counts of CollisionStats, then the non-finite and Gamma-failure flags

/**
 * The work-group size of the per-particle and per-cell kernels. OPENMM_MPC_DEVICE_BLOCK_SIZE
 * overrides it: the tests run the same collision with several sizes to show that the result does
 * not depend on the launch configuration.
 */
int chooseBlockSize(ComputeContext& cc) {
    int size = 128;
    if (const char* requested = std::getenv("OPENMM_MPC_DEVICE_BLOCK_SIZE"))
        size = std::max(1, std::atoi(requested));
    return std::min(size, cc.getMaxThreadBlockSize());
}

} // namespace

template <class T>
void CommonApplyMPCCollisionKernel::uploadReals(ComputeArray& array, const vector<double>& values) {
    vector<T> converted(values.begin(), values.end());
    array.upload(converted);
}

void CommonApplyMPCCollisionKernel::initialize(const System& system, int numThreads) {
    ContextSelector selector(cc);
    numAtoms = cc.getNumAtoms();
    doubleArithmetic = cc.getSupportsDoublePrecision();
    const int realSize = doubleArithmetic ? sizeof(double) : sizeof(float);
    vector<double> mass(numAtoms);
    for (int i = 0; i < numAtoms; i++)
        mass[i] = system.getParticleMass(i);
    masses.initialize(cc, std::max(1, numAtoms), realSize, "mpcMasses");
    weights.initialize(cc, std::max(1, numAtoms), realSize, "mpcWeights");
    if (doubleArithmetic)
        uploadReals<double>(masses, mass);
    else
        uploadReals<float>(masses, mass);
    collides.initialize<int>(cc, std::max(1, numAtoms), "mpcCollides"); // by System index: 0 for a solute
    collides.upload(vector<int>(std::max(1, numAtoms), 1));
    cellOfAtom.initialize<unsigned int>(cc, std::max(1, numAtoms), "mpcCellOfAtom");
    wrapped.initialize(cc, 3 * std::max(1, numAtoms), realSize, "mpcWrapped");
    members.initialize<int>(cc, std::max(1, numAtoms), "mpcMembers");
    cellCount.initialize<int>(cc, 1, "mpcCellCount");
    cellStart.initialize<int>(cc, 1, "mpcCellStart");
    stats.initialize<int>(cc, NUM_STATS, "mpcStats");
    blockSize = chooseBlockSize(cc);
    const int scanSize = std::min(256, cc.getMaxThreadBlockSize());
    std::map<std::string, std::string> defines;
    defines["COLL_REAL"] = doubleArithmetic ? "double" : "float";
    defines["SCAN_SIZE"] = std::to_string(scanSize);
    defines["COLL_BLOCK"] = std::to_string(blockSize);
    if (cc.getUseMixedPrecision())
        defines["MPC_MIXED_POSITIONS"] = "1";
    ComputeProgram program = cc.compileProgram(CommonMPCKernelSources::region + CommonMPCKernelSources::philox + CommonMPCKernelSources::cells +
                                               CommonMPCKernelSources::mpcCollision, defines);
    binKernel = program->createKernel("mpcBinParticles");
    startsKernel = program->createKernel("mpcCellStarts");
    scatterKernel = program->createKernel("mpcScatter");
    cellsKernel = program->createKernel("mpcCollideCells");
}

void CommonApplyMPCCollisionKernel::setParticleWeights(const vector<double>& values) {
    ContextSelector selector(cc);
    if ((int) values.size() != numAtoms)
        throw OpenMMException("MPCCollisionForce: the number of particle weights differs from the number of particles");
    if (doubleArithmetic)
        uploadReals<double>(weights, values);
    else
        uploadReals<float>(weights, values);
}

void CommonApplyMPCCollisionKernel::setNonCollidingParticles(const vector<int>& particles) {
    ContextSelector selector(cc);
    vector<int> flags(std::max(1, numAtoms), 1);
    for (int i : particles)
        flags[i] = 0;
    collides.upload(flags);
}

CollisionStats CommonApplyMPCCollisionKernel::collide(ContextImpl& context, const CollisionParams& params,
                                                      const double box[3], long long index) {
    if (params.thermostatOnly && !(params.thermostat && (params.thermostatBufferCells || params.thermostatAtomisticCells)))
        throw OpenMMException("MPCCollisionForce: a thermostat pass needs the thermostat with buffer or atomistic cells");
    ContextSelector selector(cc);
    return doubleArithmetic ? run<double>(params, box, index) : run<float>(params, box, index);
}

template <class T>
CollisionStats CommonApplyMPCCollisionKernel::run(const CollisionParams& params, const double box[3], long long index) {
    // The grid as MPCCollider::makeGrid: the shift is drawn here, on the host, from the same counters.
    const double a = params.cellSize;
    double u[4], shift[3];
    philoxUniforms(params.seed, GLOBAL_INDEX, (uint32_t) index, 0, params.thermostatOnly ? DOMAIN_THERMOSTAT_PASS : DOMAIN_GRID_SHIFT, u);
    int cells[3];
    for (int k = 0; k < 3; k++) {
        shift[k] = u[k] * a;
        const long long n = (long long) std::nearbyint(box[k] / a);
        if (n < 1)
            throw OpenMMException("MPCCollisionForce: the periodic box must hold at least one cell along each axis");
        if (n > 0x7FFFFFFF)
            throw OpenMMException("MPCCollisionForce: too many cells along an axis");
        cells[k] = (int) n;
    }
    const long long numCells = (long long) cells[0] * cells[1] * cells[2];
    if (numCells >= 0x7FFFFFFFLL)
        throw OpenMMException("MPCCollisionForce: more than 2^31 - 2 cells on the device");
    if (cellCount.getSize() < (size_t) numCells) { // first collision, or a larger box
        cellCount.resize(numCells);
        cellStart.resize(numCells);
    }
    const bool add = !argsAdded;
    argsAdded = true;
    const int flags = (params.useGeometry ? 1 : 0) | (params.geometry.sphere ? 2 : 0) | (params.thermostat ? 4 : 0) |
                      (params.thermostatOnly ? 8 : 0) | (params.thermostatBufferCells ? 16 : 0) |
                      (params.thermostatAtomisticCells ? 32 : 0);
    const uint32_t k0 = (uint32_t) (params.seed & 0xFFFFFFFFu), k1 = (uint32_t) (params.seed >> 32);
    ArrayInterface& posqCorrection = cc.getUseMixedPrecision() ? cc.getPosqCorrection() : cc.getPosq();
    Args(binKernel, add)(numAtoms)(cc.getPosq())(posqCorrection)((T) shift[0])((T) shift[1])((T) shift[2])((T) box[0])
        ((T) box[1])((T) box[2])((T) a)(cells[0])(cells[1])(cells[2])(cc.getAtomIndexArray())(collides)(cellOfAtom)(wrapped)
        (cellCount)(stats);
    Args(startsKernel, add)((int) numCells)(cellCount)(cellStart);
    Args(scatterKernel, add)(numAtoms)(cellOfAtom)(cellStart)(cellCount)(members);
    const RegionGeometry& g = params.geometry;
    Args(cellsKernel, add)((int) numCells)(cellStart)(cellCount)(members)(cc.getAtomIndexArray())(masses)(weights)(wrapped)
        (cc.getVelm())(flags)(k0)(k1)((uint32_t) index)((T) shift[0])((T) shift[1])((T) shift[2])((T) box[0])((T) box[1])
        ((T) box[2])((T) g.center[0])((T) g.center[1])((T) g.center[2])((T) g.inner)((T) g.bufferWidth)
        ((T) std::cos(params.rotationAngle))((T) std::sin(params.rotationAngle))((T) params.kT)(stats);
    cc.clearBuffer(cellCount);
    cc.clearBuffer(stats);
    binKernel->execute(numAtoms, blockSize);
    const int scanSize = std::min(256, cc.getMaxThreadBlockSize());
    startsKernel->execute(scanSize, scanSize);
    scatterKernel->execute(numAtoms, blockSize);
    cellsKernel->execute((int) numCells, blockSize);
    vector<int> counts;
    stats.download(counts);
    if (counts[4])
        throw OpenMMException("MPCCollisionForce: a particle position is not finite");
    if (counts[5])
        throw OpenMMException("MPCCollisionForce: a Gamma draw was not accepted after 64 rounds");
    CollisionStats result;
    result.occupiedCells = counts[0];
    result.candidateCells = counts[1];
    result.collidedCells = counts[2];
    result.collidedParticles = counts[3];
    return result;
}

std::string CommonApplyMPCCollisionKernel::describe() const {
    const std::string precision = cc.getUseDoublePrecision() ? "double" : cc.getUseMixedPrecision() ? "mixed" : "single";
    return "common-compute collision kernel (" + precision + " precision, " +
           (doubleArithmetic ? "double" : "float") + " arithmetic)";
}
