#ifndef OPENMM_MPC_COLLISION_FORCE_H_
#define OPENMM_MPC_COLLISION_FORCE_H_

// The MPC collision as an OpenMM::Force. Its Impl asks the platform for an ApplyMPCCollisionKernel
// (MPCKernels.h): the host collider on Reference and CPU, the common-compute kernel on OpenCL.

#include "WeightSource.h"
#include "openmm/Context.h"
#include "openmm/Force.h"
#include <map>
#include <string>
#include <vector>

namespace OpenMMMPC {

struct CollisionParams;

/**
 * The MPC (SRD, random axis) collision. Adds no force; every collisionInterval steps, at the start
 * of the step whose step count s > 0 is a multiple of the interval, it replaces the velocities by
 * those of collision number s / collisionInterval (see openmm_mpc/reference/collision.py).
 * Default weight source: slab geometry with zero widths, i.e. w = 0 everywhere (pure MPC).
 */
class MPCCollisionForce : public OpenMM::Force, public WeightSource {
public:
    MPCCollisionForce(double cellSize, int collisionInterval, double rotationAngle, unsigned long long seed);
    double getCellSize() const { return cellSize; }
    int getCollisionInterval() const { return collisionInterval; }
    double getRotationAngle() const { return rotationAngle; }
    unsigned long long getSeed() const { return seed; }
    /** Enable (temperature in K) or disable the MBS cell thermostat. */
    void setThermostat(bool enabled, double temperature);
    bool getThermostatEnabled() const { return thermostat; }
    double getThermostatTemperature() const { return temperature; }
    /**
     * Set an on/off option of the collision rule by name (all false by default), e.g.
     * "thermostat.buffer_cells" (also rescale, without rotation, the non-colliding cells with
     * 0 < P < 1) or "thermostat.atomistic_cells" (also the cells with P = 0, the LJ region).
     * The names are those of internal/CollisionParams.h's collisionOptions(); another throws.
     */
    void setOption(const std::string& name, bool value);
    bool getOption(const std::string& name) const;
    /** The names setOption takes. */
    std::vector<std::string> getOptionNames() const;
    /**
     * Thermostat passes m between collisions (0, the default: none). With collision interval n, pass
     * j = 1 ... m is at the step floor(j n / (m + 1)) after each collision step; the cells that the
     * buffer-cell and atomistic-cell flags name are rescaled, not rotated, on a fresh random grid
     * keyed on the step, and the cells with P = 1 are untouched. Needs m < n.
     */
    void setThermostatPasses(int passes);
    int getThermostatPasses() const { return thermostatPasses; }
    /** Whether MD step ``step`` is a thermostat pass (see setThermostatPasses). */
    bool isThermostatPassStep(long long step) const;
    /** Threads for the collision; 0 (default): the CPU platform's Threads, else all cores. */
    void setNumThreads(int numThreads);
    int getNumThreads() const { return numThreads; }
    /** Particles that never collide (a solute's, always atomistic): left out of every cell, their
     *  velocities untouched. Distinct indices >= 0; replaces any earlier set. */
    void setNonCollidingParticles(const std::vector<int>& indices);
    const std::vector<int>& getNonCollidingParticles() const { return nonColliding; }
    /** Copy geometry or weights and the thermostat settings into a Context. */
    void updateParametersInContext(OpenMM::Context& context);
    /** [collisionIndex, occupied, candidate, collided cells, collided particles] of the last collision in the Context (collisionIndex -1: none yet). */
    std::vector<long long> getLastCollisionStats(OpenMM::Context& context) const;
    /** Which kernel collides in the Context, e.g. "OpenCL common kernel (double)" (for the run's log). */
    std::string getKernelName(OpenMM::Context& context) const;
    bool usesPeriodicBoundaryConditions() const { return true; }
    /** The collision parameters as the kernel sees them (thermostatOnly false). */
    CollisionParams collisionParams() const;
protected:
    OpenMM::ForceImpl* createImpl() const;
private:
    std::vector<int> nonColliding;
    double cellSize, rotationAngle;
    int collisionInterval;
    unsigned long long seed;
    bool thermostat = false;
    std::map<std::string, bool> options;
    int thermostatPasses = 0;
    double temperature = 0.0;
    int numThreads = 0;
};

} // namespace OpenMMMPC

#endif
