#include "internal/BufferForceImpl.h"
#include "internal/ImplUtilities.h"
#include "openmm/OpenMMException.h"
#include <algorithm>
#include <cmath>

using namespace OpenMM;
using namespace OpenMMMPC;
using std::vector;

void BufferForceImpl::initialize(ContextImpl& context) {
    CustomCPPForceImpl::initialize(context);
    geometry.center = owner.getSlabCenter();
    geometry.atomisticWidth = owner.getAtomisticWidth();
    geometry.bufferWidth = owner.getBufferWidth();
    copyTable();
}

double BufferForceImpl::computeForce(ContextImpl& context, const vector<Vec3>& positions, vector<Vec3>& forces) {
    double box[3];
    orthorhombicBox(context, box, "BufferForce");
    const double lx = box[0];
    const int intervals = (int) table.size() - 1;
    const double h = lx / intervals;
    double energy = 0.0;
    for (size_t i = 0; i < positions.size(); i++) {
        forces[i] = Vec3();
        double x = positions[i][0];
        if (!geometry.inBuffer(x, lx))
            continue;
        x -= lx * std::floor(x / lx);
        double scaled = x / h;
        int node = std::min(std::max((int) std::floor(scaled), 0), intervals - 1);
        double t = scaled - node;
        double f0 = table[node], f1 = table[node + 1];
        forces[i][0] = f0 + t * (f1 - f0);
        energy -= h * (cumulative[node] + t * f0 + 0.5 * t * t * (f1 - f0));
    }
    return energy;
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
