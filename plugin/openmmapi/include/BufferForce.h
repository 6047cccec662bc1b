#ifndef OPENMM_MPC_BUFFER_FORCE_H_
#define OPENMM_MPC_BUFFER_FORCE_H_

#include "WeightSource.h"
#include "openmm/Context.h"
#include "openmm/Force.h"
#include <string>
#include <vector>

namespace OpenMMMPC {

/**
 * A tabulated force in the region's coordinate, linearly interpolated from n+1 equally spaced values
 * (kJ/mol/nm), applied only to particles strictly inside the hybrid layer.
 * Slab (the constructor's region): F_x(x) on [0, Lx]; the energy of a particle in a layer is
 * U(x) = -integral_0^x F of the interpolant (x wrapped into [0, Lx)), 0 elsewhere.
 * Sphere (setSphereGeometry): F(r) along the outward normal on [0, L_min/2], r the minimum-image
 * distance to the centre; U(r) = -integral_0^q F with q = r clamped to the shell [R, R + b], so that
 * U is continuous everywhere and constant (no force) outside the shell.
 * With setRemoveNetForce(true) the layer's mean force is subtracted from each of its particles at
 * every evaluation, so that the force gives the fluid no net impulse where it acts (a region that
 * moves with a solute otherwise pushes the solvent after it, and only the whole box's momentum
 * removal takes the push back); the force is then no longer the gradient of the energy above, which
 * stays the table's.
 * With a motion-correction time tau != 0 and a region velocity v (setMotionCorrection), particles in
 * the layer also get U = tau v.F, F the table's vector field (F(r) r-hat; F_x(x) x-hat for a slab),
 * and its force -grad U: a correction, linear in v, to the drag a moving region exerts on the fluid
 * it passes (docs/theory.md). setMotionCorrectionTable gives the correction a field G of its own in
 * place of F (U = tau v.G, G on the table's nodes, interpolated alike): a shape that need not follow
 * the table's. With a core reach d > 0 (setCoreReach) the layer reaches d into the core: the force acts
 * on the particles strictly inside R - d < r < R + b (sphere; the slab's half-width likewise, each layer
 * widened towards the centre plane), R - d taken as 0 where d > R, and a sphere's r is clamped to
 * that wider interval: a table iterated over the core's edge too. Call updateParametersInContext after changing
 * any of these in a Context.
 */
class BufferForce : public OpenMM::Force, public RegionSource {
public:
    BufferForce(const std::vector<double>& table, double center, double atomisticWidth, double bufferWidth);
    void setTable(const std::vector<double>& table);
    const std::vector<double>& getTable() const { return table; }
    /** Subtract the hybrid layer's mean force from each of its particles (default false). */
    void setRemoveNetForce(bool remove) { removeNetForce = remove; }
    bool getRemoveNetForce() const { return removeNetForce; }
    /** tau (ps; 0, the default, is none) and the region's velocity v (nm/ps) of the motion correction. */
    void setMotionCorrection(double time, double velocityX, double velocityY, double velocityZ);
    double getMotionCorrectionTime() const { return motionCorrectionTime; }
    std::vector<double> getRegionVelocity() const { return {regionVelocity[0], regionVelocity[1], regionVelocity[2]}; }
    /** The motion correction's field G (kJ/mol/nm) on the table's nodes, with the table's length when the
     *  force is evaluated; empty (the default): the table itself. */
    void setMotionCorrectionTable(const std::vector<double>& field);
    const std::vector<double>& getMotionCorrectionTable() const { return motionCorrectionTable; }
    /** How far (nm, >= 0; default 0: the hybrid layer only) the force reaches into the core. */
    void setCoreReach(double reach);
    double getCoreReach() const { return coreReach; }
    /** Copy the table and the geometry into a Context (a region may be resized or moved during a run). */
    void updateParametersInContext(OpenMM::Context& context);
    /** Which kernel computes the force in the Context (a device kernel, or host code), for the run's log. */
    std::string getKernelName(OpenMM::Context& context) const;
    bool usesPeriodicBoundaryConditions() const { return true; }
protected:
    OpenMM::ForceImpl* createImpl() const;
private:
    std::vector<double> table;
    bool removeNetForce = false;
    double motionCorrectionTime = 0.0;
    double regionVelocity[3] = {0.0, 0.0, 0.0};
    std::vector<double> motionCorrectionTable;
    double coreReach = 0.0;
};

} // namespace OpenMMMPC

#endif
