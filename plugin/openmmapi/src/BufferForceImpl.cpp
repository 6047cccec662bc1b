#include "internal/BufferForceImpl.h"
#include "internal/ImplUtilities.h"
#include "MPCKernels.h"
#include "openmm/OpenMMException.h"
#include <algorithm>
#include <cmath>
#include <string>

using namespace OpenMM;
using namespace OpenMMMPC;
using std::vector;

void BufferForceImpl::initialize(ContextImpl& context) {
    chooseKernel(context, CalcBufferForceKernel::Name());
    updateParametersInContext(context);
    if (!onDevice)
        team = makeWorkers(resolveThreads(context, 0));
}

void BufferForceImpl::updateParametersInContext(ContextImpl& context) {
    // The layer where the force acts: the region's hybrid layer, widened by the reach into the core.
    geometry = geometryOf(owner);
    const double reach = std::min(owner.getCoreReach(), geometry.inner);
    geometry.inner -= reach;
    geometry.bufferWidth += reach;
    removeNetForce = owner.getRemoveNetForce();
    correction = MotionCorrection();
    correction.time = owner.getMotionCorrectionTime();
    const vector<double> velocity = owner.getRegionVelocity();
    for (int k = 0; k < 3; k++)
        correction.velocity[k] = velocity[k];
    copyTable();
    correction.field = owner.getMotionCorrectionTable().empty() ? table : owner.getMotionCorrectionTable();
    if (correction.field.size() != table.size())
        throw OpenMMException("BufferForce: the motion correction's table must have the table's length (" +
                              std::to_string(table.size()) + " values), got " + std::to_string(correction.field.size()));
    if (onDevice)
        deviceKernel.getAs<CalcBufferForceKernel>().setParameters(table, geometry, removeNetForce, correction);
}

std::string BufferForceImpl::describeKernel() const {
    return onDevice ? describeDeviceKernel() : "host code (CustomCPPForceImpl)";
}

double BufferForceImpl::computeForce(ContextImpl& context, const vector<Vec3>& positions, vector<Vec3>& forces) {
    return evaluate(context, positions, forces, true);
}

void BufferForceImpl::computeOnSubset(ContextImpl& context, const vector<int>& indices, const vector<Vec3>& positions,
                                      vector<Vec3>& forces, bool subsetChanged) {
    forces.resize(positions.size());
    evaluate(context, positions, forces, false);
}

double BufferForceImpl::evaluate(ContextImpl& context, const vector<Vec3>& positions, vector<Vec3>& forces,
                                 bool includeEnergy) {
    double box[3];
    orthorhombicBox(context, box, "BufferForce");
    const int intervals = (int) table.size() - 1;
    // Node spacing: the table spans half the smallest edge (sphere) or the box's x (slab).
    const double h = geometry.sphere ? 0.5 * std::min(box[0], std::min(box[1], box[2])) / intervals : box[0] / intervals;
    const int n = (int) positions.size();
    vector<int> layer; // the particles the force acts on (index order), for removeNetForce
    double energy = 0.0;
    if (includeEnergy) {
        for (int i = 0; i < n; i++)
            if (forceAt(positions[i], box, h, forces[i], &energy) && removeNetForce)
                layer.push_back(i);
    }
    else {
        threadLayers.resize(threadCount(team.get()));
        parallel(team.get(), [&](int thread, int numThreads) {
            int begin, end;
            threadRange(n, thread, numThreads, begin, end);
            vector<int>& mine = threadLayers[thread];
            mine.clear();
            for (int i = begin; i < end; i++)
                if (forceAt(positions[i], box, h, forces[i], nullptr) && removeNetForce)
                    mine.push_back(i);
        });
        for (const vector<int>& mine : threadLayers)
            layer.insert(layer.end(), mine.begin(), mine.end());
    }
    subtractMeanForce(layer, forces);
    return energy;
}

bool BufferForceImpl::forceAt(const Vec3& position, const double box[3], double h, Vec3& force, double* energy) const {
    force = Vec3();
    double scratch = 0.0;
    double& sum = energy != nullptr ? *energy : scratch;
    const bool corrected = correction.active();
    const double tau = correction.time, *v = correction.velocity;
    if (geometry.sphere) { // F(r) r-hat in the (widened) shell; outside it r is clamped to its edges
        const double outer = geometry.inner + geometry.bufferWidth;
        double d[3];
        for (int k = 0; k < 3; k++)
            d[k] = RegionGeometry::minimumImage(position[k] - geometry.center[k], box[k]);
        const double r = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        const bool inShell = r > geometry.inner && r < outer;
        if (!inShell && energy == nullptr)
            return false; // no force here, and the clamped energy is not wanted
        double radial;
        sum += interpolate(std::min(std::max(r, geometry.inner), outer), h, radial);
        if (!inShell)
            return false;
        for (int k = 0; k < 3; k++)
            force[k] = radial * d[k] / r;
        if (corrected) { // U = tau G(r) (v.r-hat); -grad U = -tau [G' u r-hat + (G/r)(v - u r-hat)]
            double field, fieldSlope;
            interpolateField(r, h, field, fieldSlope);
            const double u = (v[0] * d[0] + v[1] * d[1] + v[2] * d[2]) / r;
            sum += tau * field * u;
            for (int k = 0; k < 3; k++)
                force[k] -= tau * (fieldSlope * u * d[k] / r + field / r * (v[k] - u * d[k] / r));
        }
        return true;
    }
    const double r[3] = {position[0], position[1], position[2]};
    if (!geometry.inBuffer(r, box))
        return false;
    const double lx = box[0];
    double x = r[0];
    x -= lx * std::floor(x / lx);
    sum += interpolate(x, h, force[0]);
    if (corrected) { // U = tau v_x G_x(x)
        double field, fieldSlope;
        interpolateField(x, h, field, fieldSlope);
        sum += tau * v[0] * field;
        force[0] -= tau * v[0] * fieldSlope;
    }
    return true;
}

void BufferForceImpl::subtractMeanForce(const vector<int>& layer, vector<Vec3>& forces) const {
    if (layer.empty())
        return;
    Vec3 net;
    for (int i : layer)
        net += forces[i];
    const Vec3 mean = net / (double) layer.size();
    for (int i : layer)
        forces[i] -= mean;
}

double BufferForceImpl::interpolate(double q, double h, double& force) const {
    const int intervals = (int) table.size() - 1;
    double scaled = q / h;
    int node = std::min(std::max((int) std::floor(scaled), 0), intervals - 1);
    double t = scaled - node;
    double f0 = table[node], f1 = table[node + 1];
    force = f0 + t * (f1 - f0);
    return -h * (cumulative[node] + t * f0 + 0.5 * t * t * (f1 - f0));
}

void BufferForceImpl::interpolateField(double q, double h, double& field, double& slope) const {
    const std::vector<double>& values = correction.field;
    const int intervals = (int) values.size() - 1;
    double scaled = q / h;
    int node = std::min(std::max((int) std::floor(scaled), 0), intervals - 1);
    double t = scaled - node;
    field = values[node] + t * (values[node + 1] - values[node]);
    slope = (values[node + 1] - values[node]) / h;
}

void BufferForceImpl::copyTable() {
    table = owner.getTable();
    if (table.size() < 2)
        throw OpenMMException("BufferForce: the table needs at least 2 values");
    // cumulative[k] = integral from node 0 to node k of the interpolant, in units of the spacing h
    cumulative.assign(table.size(), 0.0);
    for (size_t k = 1; k < table.size(); k++)
        cumulative[k] = cumulative[k - 1] + 0.5 * (table[k - 1] + table[k]);
}
