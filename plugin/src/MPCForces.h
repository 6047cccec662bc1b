#ifndef OPENMM_MPC_FORCES_H_
#define OPENMM_MPC_FORCES_H_

// The openmm-mpc native forces. Each is an OpenMM::Force whose implementation is a
// CustomCPPForceImpl, so one C++ implementation serves every platform.

#include "MPCCollision.h"
#include "openmm/Context.h"
#include "openmm/Force.h"
#include <string>
#include <vector>

namespace OpenMMMPC {

/** How a force obtains the per-particle resolution weight w. */
class WeightSource {
public:
    /** w from the slab switching function (cos^2) at the current positions. */
    void setSlabGeometry(double center, double atomisticWidth, double bufferWidth);
    /** Fixed per-particle weights in [0, 1]; switches the force to per-particle mode. */
    void setParticleWeights(const std::vector<double>& weights);
    bool usesSlabGeometry() const { return slab; }
    double getSlabCenter() const { return center; }
    double getAtomisticWidth() const { return atomisticWidth; }
    double getBufferWidth() const { return bufferWidth; }
    const std::vector<double>& getParticleWeights() const { return weights; }
protected:
    bool slab = true;
    double center = 0.0, atomisticWidth = 0.0, bufferWidth = 0.0;
    std::vector<double> weights;
};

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
    /** Also thermostat (rescale without rotation) the non-colliding cells with 0 < P < 1. Default false. */
    void setThermostatBufferCells(bool enabled) { thermostatBufferCells = enabled; }
    bool getThermostatBufferCells() const { return thermostatBufferCells; }
    /** Also thermostat (rescale without rotation) the cells with P = 0, the LJ region. Default false. */
    void setThermostatAtomisticCells(bool enabled) { thermostatAtomisticCells = enabled; }
    bool getThermostatAtomisticCells() const { return thermostatAtomisticCells; }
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
    /** Copy geometry or weights and the thermostat settings into a Context. */
    void updateParametersInContext(OpenMM::Context& context);
    /** [collisionIndex, occupied, candidate, collided cells, collided particles] of the last collision in the Context (collisionIndex -1: none yet). */
    std::vector<long long> getLastCollisionStats(OpenMM::Context& context) const;
    /**
     * One collision on flat arrays, without a Context: positions and velocities 3n values (nm, nm/ps),
     * masses n values (amu), box 3 lengths (nm). Returns the new velocities (3n values).
     */
    std::vector<double> collide(const std::vector<double>& positions, const std::vector<double>& velocities,
                                const std::vector<double>& masses, const std::vector<double>& boxLengths,
                                long long collisionIndex, int numThreads = 1) const;
    bool usesPeriodicBoundaryConditions() const { return true; }
    /** The collision parameters as the kernel sees them (thermostatOnly false). */
    CollisionParams collisionParams() const;
protected:
    OpenMM::ForceImpl* createImpl() const;
private:
    double cellSize, rotationAngle;
    int collisionInterval;
    unsigned long long seed;
    bool thermostat = false;
    bool thermostatBufferCells = false;
    bool thermostatAtomisticCells = false;
    int thermostatPasses = 0;
    double temperature = 0.0;
    int numThreads = 0;
};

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

/**
 * Weighted Lennard-Jones: f_ij = w_i w_j f_ij^LJ (no grad-w term), energy sum w_i w_j (U(r) - U(rc)),
 * periodic minimum image, cutoff rc, own neighbour list with a skin. Particles with w = 0 do no work.
 */
class WeightedLJForce : public OpenMM::Force, public WeightSource {
public:
    WeightedLJForce(double sigma, double epsilon, double cutoff, double skin);
    double getSigma() const { return sigma; }
    double getEpsilon() const { return epsilon; }
    double getCutoff() const { return cutoff; }
    double getSkin() const { return skin; }
    /** Capped core below this distance, nm (0, the default: none); in [0, cutoff). */
    void setCapDistance(double capDistance);
    double getCapDistance() const { return capDistance; }
    /** Threads; 0 (default): the CPU platform's Threads, else all cores. */
    void setNumThreads(int numThreads);
    int getNumThreads() const { return numThreads; }
    void updateParametersInContext(OpenMM::Context& context);
    /** The pair virial sum_{i<j} r_ij (x) F_ij of the last evaluation in the Context, 9 values row-major (kJ/mol). */
    std::vector<double> getLastVirial(OpenMM::Context& context) const;
    bool usesPeriodicBoundaryConditions() const { return true; }
protected:
    OpenMM::ForceImpl* createImpl() const;
private:
    double sigma, epsilon, cutoff, skin;
    double capDistance = 0.0;
    int numThreads = 0;
};

/** Register the XmlSerializer proxies (done when the Python module is imported). */
void registerSerializationProxies();

/** Whether WeightedLJForce was compiled with its kernel. */
bool hasWeightedLJKernel();

} // namespace OpenMMMPC

#endif
