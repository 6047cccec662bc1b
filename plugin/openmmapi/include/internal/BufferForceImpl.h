#ifndef OPENMM_MPC_BUFFER_FORCE_IMPL_H_
#define OPENMM_MPC_BUFFER_FORCE_IMPL_H_

#include "BufferForce.h"
#include "internal/RegionWeight.h"
#include "internal/DeviceOrHostForceImpl.h"
#include "Parallel.h"
#include <memory>
#include <string>
#include <vector>

namespace OpenMMMPC {

/**
 * The table interpolant as a force on the particles in the hybrid layers: along x (slab) or r (sphere).
 * The platform's CalcBufferForceKernel where it has one (OpenCL, CUDA), else host code (CustomCPPForceImpl).
 */
class BufferForceImpl : public DeviceOrHostForceImpl {
public:
    explicit BufferForceImpl(const BufferForce& owner) : DeviceOrHostForceImpl(owner), owner(owner) {}
    const BufferForce& getOwner() const { return owner; }
    void initialize(OpenMM::ContextImpl& context);
    double computeForce(OpenMM::ContextImpl& context, const std::vector<OpenMM::Vec3>& positions,
                        std::vector<OpenMM::Vec3>& forces);
    /** The table and the geometry (a region resized or moved during a run). */
    void updateParametersInContext(OpenMM::ContextImpl& context);
    /** Which kernel computes the force, for the run's log. */
    std::string describeKernel() const;
    bool actsInRegionOnly() const { return true; }
    RegionGeometry actingRegion() const { return geometry; }
    /** The force on the given particles (it has no list: the subset only bounds the loop). */
    void computeOnSubset(OpenMM::ContextImpl& context, const std::vector<int>& indices,
                         const std::vector<OpenMM::Vec3>& positions,
                         std::vector<OpenMM::Vec3>& forces, bool subsetChanged);
private:
    /** Forces (sized as positions, overwritten) and, with includeEnergy, the energy of the given particles.
     *  Without the energy the particles are shared out among the threads; each one's force is the same. */
    double evaluate(OpenMM::ContextImpl& context, const std::vector<OpenMM::Vec3>& positions,
                    std::vector<OpenMM::Vec3>& forces, bool includeEnergy);
    /** The force on the particle at r, its (clamped) energy added to *energy unless that is null; whether
     *  the particle lies where the force acts. */
    bool forceAt(const OpenMM::Vec3& r, const double box[3], double h, OpenMM::Vec3& force, double* energy) const;
    /** Subtract the mean of the forces on the layer's particles (indices) from each of them (no net impulse). */
    void subtractMeanForce(const std::vector<int>& layer, std::vector<OpenMM::Vec3>& forces) const;
    void copyTable();
    /** U and F_r of the interpolant at coordinate q on nodes h apart. */
    double interpolate(double q, double h, double& force) const;
    /** The motion correction's G at q, linearly interpolated as the table, and its slope dG/dq there. */
    void interpolateField(double q, double h, double& field, double& slope) const;
    const BufferForce& owner;
    RegionGeometry geometry; ///< where the force acts: the hybrid layer, widened by the core reach
    bool removeNetForce = false;
    MotionCorrection correction;
    std::vector<double> table, cumulative; ///< cumulative: in units of the node spacing h (h follows the current box)
    std::shared_ptr<Workers> team;          ///< the host threads (none for one)
    std::vector<std::vector<int> > threadLayers; ///< scratch: each thread's particles of the layer, in index order
};

} // namespace OpenMMMPC

#endif
