#include "BufferForce.h"
#include "internal/BufferForceImpl.h"
#include "openmm/OpenMMException.h"
#include <cmath>

using namespace OpenMM;
using namespace OpenMMMPC;
using std::vector;

BufferForce::BufferForce(const vector<double>& table, double center, double atomisticWidth, double bufferWidth) {
    setTable(table);
    if (!(atomisticWidth >= 0.0) || !(bufferWidth >= 0.0))
        throw OpenMMException("BufferForce: widths must be >= 0");
    setSlabGeometry(center, atomisticWidth, bufferWidth);
}

void BufferForce::setTable(const vector<double>& table) {
    if (table.size() < 2)
        throw OpenMMException("BufferForce: the table needs at least 2 values");
    this->table = table;
}

void BufferForce::setMotionCorrection(double time, double velocityX, double velocityY, double velocityZ) {
    if (!std::isfinite(time) || !std::isfinite(velocityX) || !std::isfinite(velocityY) || !std::isfinite(velocityZ))
        throw OpenMMException("BufferForce: the motion correction's time and velocity must be finite");
    motionCorrectionTime = time;
    regionVelocity[0] = velocityX;
    regionVelocity[1] = velocityY;
    regionVelocity[2] = velocityZ;
}

void BufferForce::setMotionCorrectionTable(const vector<double>& field) {
    if (field.size() == 1)
        throw OpenMMException("BufferForce: the motion correction's table needs at least 2 values, or none");
    for (double value : field)
        if (!std::isfinite(value))
            throw OpenMMException("BufferForce: the motion correction's table must be finite");
    motionCorrectionTable = field;
}

void BufferForce::setCoreReach(double reach) {
    if (!(reach >= 0.0) || !std::isfinite(reach))
        throw OpenMMException("BufferForce: the core reach must be finite and >= 0 nm");
    coreReach = reach;
}

ForceImpl* BufferForce::createImpl() const {
    return new BufferForceImpl(*this);
}

void BufferForce::updateParametersInContext(Context& context) {
    dynamic_cast<BufferForceImpl&>(getImplInContext(context)).updateParametersInContext(getContextImpl(context));
}

std::string BufferForce::getKernelName(Context& context) const {
    return dynamic_cast<const BufferForceImpl&>(getImplInContext(context)).describeKernel();
}
