#ifndef OPENMM_MPC_BUFFER_FORCE_H_
#define OPENMM_MPC_BUFFER_FORCE_H_

#include "openmm/Context.h"
#include "openmm/Force.h"
#include <vector>

namespace OpenMMMPC {

/**
 * A tabulated force along x, F_x(x) linearly interpolated from n+1 equally spaced values on [0, Lx]
 * (kJ/mol/nm), applied only to particles strictly inside the slab's hybrid layers. The energy of a
 * particle there is U(x) = -integral_0^x F of the interpolant (x wrapped into [0, Lx)).
 */
class BufferForce : public OpenMM::Force {
public:
    BufferForce(const std::vector<double>& table, double center, double atomisticWidth, double bufferWidth);
    void setTable(const std::vector<double>& table);
    const std::vector<double>& getTable() const { return table; }
    double getSlabCenter() const { return center; }
    double getAtomisticWidth() const { return atomisticWidth; }
    double getBufferWidth() const { return bufferWidth; }
    /** Copy the table into a Context. */
    void updateParametersInContext(OpenMM::Context& context);
    bool usesPeriodicBoundaryConditions() const { return true; }
protected:
    OpenMM::ForceImpl* createImpl() const;
private:
    std::vector<double> table;
    double center, atomisticWidth, bufferWidth;
};

} // namespace OpenMMMPC

#endif
