#include "CommonBufferForceKernel.h"
#include "CommonMPCKernelSources.h"
#include "DeviceBox.h"
#include "KernelArgs.h"
#include "openmm/OpenMMException.h"
#include "openmm/common/ComputeForceInfo.h"
#include "openmm/common/ContextSelector.h"
#include <algorithm>
#include <map>
#include <string>

using namespace OpenMM;
using namespace OpenMMMPC;
using std::vector;

void CommonCalcBufferForceKernel::setParameters(const vector<double>& values, const RegionGeometry& region,
                                                bool removeNet, const MotionCorrection& motion) {
    if (values.size() < 2)
        throw OpenMMException("BufferForce: the table needs at least 2 values");
    ContextSelector selector(cc);
    if (!kernel) { // first call: arrays and program (the table's length is fixed from here on)
        doubleArithmetic = cc.getSupportsDoublePrecision();
        const int realSize = doubleArithmetic ? sizeof(double) : sizeof(float);
        table.initialize(cc, values.size(), realSize, "mpcBufferTable");
        cumulative.initialize(cc, values.size(), realSize, "mpcBufferCumulative");
        field.initialize(cc, values.size(), realSize, "mpcBufferCorrectionField");
        std::map<std::string, std::string> defines;
        defines["COLL_REAL"] = doubleArithmetic ? "double" : "float";
        defines["PADDED_NUM_ATOMS"] = std::to_string(cc.getPaddedNumAtoms());
        if (cc.getUseMixedPrecision())
            defines["MPC_MIXED_POSITIONS"] = "1";
        ComputeProgram program = cc.compileProgram(CommonMPCKernelSources::region + CommonMPCKernelSources::bufferForce,
                                                   defines);
        kernel = program->createKernel("mpcBufferForce");
        meanKernel = program->createKernel("mpcBufferRemoveMean");
        layerSum.initialize<long long>(cc, 4, "mpcBufferLayerSum");
        cc.addForce(new ComputeForceInfo()); // no per-particle parameters: OpenMM may reorder atoms freely
    }
    if (values.size() != table.getSize())
        throw OpenMMException("BufferForce: the table's length cannot change in a Context");
    if (motion.field.size() != values.size()) // BufferForceImpl fills it with the table's length
        throw OpenMMException("BufferForce: the motion correction's table must have the table's length");
    // cumulative[k]: integral of the interpolant from node 0 to node k in units of h, as BufferForceImpl::copyTable
    vector<double> integral(values.size(), 0.0);
    for (size_t k = 1; k < values.size(); k++)
        integral[k] = integral[k - 1] + 0.5 * (values[k - 1] + values[k]);
    if (doubleArithmetic) {
        table.upload(values);
        cumulative.upload(integral);
        field.upload(motion.field);
    }
    else {
        table.upload(vector<float>(values.begin(), values.end()));
        cumulative.upload(vector<float>(integral.begin(), integral.end()));
        field.upload(vector<float>(motion.field.begin(), motion.field.end()));
    }
    intervals = (int) values.size() - 1;
    geometry = region;
    removeNetForce = removeNet;
    correction = motion;
}

double CommonCalcBufferForceKernel::execute(ContextImpl& context, bool includeForces, bool includeEnergy) {
    if (!kernel)
        throw OpenMMException("BufferForce: the device kernel has no parameters");
    ContextSelector selector(cc);
    if (doubleArithmetic)
        launch<double>(includeForces, includeEnergy);
    else
        launch<float>(includeForces, includeEnergy);
    return 0.0; // the energy is in the energy buffer, which the platform sums
}

template <class T>
void CommonCalcBufferForceKernel::launch(bool includeForces, bool includeEnergy) {
    double box[3];
    rectangularBox(cc, box, "BufferForce");
    // the node spacing follows the current box, as on the CPU
    const double h = geometry.sphere ? 0.5 * std::min(box[0], std::min(box[1], box[2])) / intervals : box[0] / intervals;
    ArrayInterface& posqCorrection = cc.getUseMixedPrecision() ? cc.getPosqCorrection() : cc.getPosq();
    Args(kernel, !argsAdded)(cc.getNumAtoms())(cc.getPosq())(posqCorrection)(cc.getLongForceBuffer())(cc.getEnergyBuffer())
        (table)(cumulative)(intervals)((T) h)((int) geometry.sphere)((T) geometry.center[0])((T) geometry.center[1])
        ((T) geometry.center[2])((T) geometry.inner)((T) geometry.bufferWidth)((T) box[0])((T) box[1])((T) box[2])
        ((int) includeForces)((int) includeEnergy)((int) (removeNetForce && includeForces))(layerSum)
        ((T) (correction.active() ? correction.time : 0.0))((T) correction.velocity[0])((T) correction.velocity[1])
        ((T) correction.velocity[2])(field);
    argsAdded = true;
    if (removeNetForce && includeForces)
        cc.clearBuffer(layerSum);
    kernel->execute(cc.getNumAtoms());
    if (!(removeNetForce && includeForces))
        return;
    // The layer's mean force off each of its particles: the sum is in fixed point, so it does not
    // depend on the order the work items added to it.
    Args(meanKernel, !meanArgsAdded)(cc.getNumAtoms())(cc.getPosq())(posqCorrection)(cc.getLongForceBuffer())(layerSum)
        ((int) geometry.sphere)((T) geometry.center[0])((T) geometry.center[1])((T) geometry.center[2])
        ((T) geometry.inner)((T) geometry.bufferWidth)((T) box[0])((T) box[1])((T) box[2]);
    meanArgsAdded = true;
    meanKernel->execute(cc.getNumAtoms());
}

std::string CommonCalcBufferForceKernel::describe() const {
    const std::string precision = cc.getUseDoublePrecision() ? "double" : cc.getUseMixedPrecision() ? "mixed" : "single";
    return "common-compute buffer-force kernel (" + precision + " precision, " + (doubleArithmetic ? "double" : "float") +
           " arithmetic)";
}
