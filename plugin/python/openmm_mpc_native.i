%module openmm_mpc_native

// Declarations only: the C++ behind the %extend methods is plugin/python/src/OpenMMMPCPython.cpp.
// The one function defined here, isNumpyAvailable, is what OpenMM's typemaps call; it must live in
// the wrapper's translation unit, where NumPy's C API table is initialised (as in OpenMM's header.i).

%{
#define NPY_NO_DEPRECATED_API NPY_1_7_API_VERSION
#include <numpy/arrayobject.h>

static bool isNumpyAvailable() {
    static bool initialized = false, available = false;
    if (!initialized) {
        initialized = true;
        available = (_import_array() >= 0);
        if (!available)
            PyErr_Clear();
    }
    return available;
}
%}

%import(module="openmm") "swig/OpenMMSwigHeaders.i"
%include "swig/typemaps.i"
%include <std_string.i>
%include <stdint.i>

%{
#include "OpenMMMPCPython.h"
#include "OpenMM.h"
#include "OpenMMAmoeba.h"
#include "OpenMMDrude.h"
#include "openmm/RPMDIntegrator.h"
#include "openmm/RPMDMonteCarloBarostat.h"
#include <vector>
%}

%exception {
    try {
        $action
    }
    catch (std::exception& e) {
        PyErr_SetString(openmmMpcExceptionType(), e.what());
        SWIG_fail;
    }
}

%typemap(out) std::vector<double> {
    $result = PyList_New($1.size());
    for (size_t i = 0; i < $1.size(); i++)
        PyList_SET_ITEM($result, i, PyFloat_FromDouble($1[i]));
}
%typemap(out) const std::vector<double>& {
    $result = PyList_New($1->size());
    for (size_t i = 0; i < $1->size(); i++)
        PyList_SET_ITEM($result, i, PyFloat_FromDouble((*$1)[i]));
}
%typemap(out) std::vector<long long> {
    $result = PyList_New($1.size());
    for (size_t i = 0; i < $1.size(); i++)
        PyList_SET_ITEM($result, i, PyLong_FromLongLong($1[i]));
}
// Solute indices (WeightedLJForce::setSoluteParticles): any sequence of Python ints.
%typemap(in) const std::vector<int>& (std::vector<int> v) {
    PyObject* seq = PySequence_Fast($input, "expected a sequence of particle indices");
    if (seq == NULL) SWIG_fail;
    const Py_ssize_t n = PySequence_Fast_GET_SIZE(seq);
    v.resize(n);
    for (Py_ssize_t i = 0; i < n; i++) {
        v[i] = (int) PyLong_AsLong(PySequence_Fast_GET_ITEM(seq, i));
        if (PyErr_Occurred()) {
            Py_DECREF(seq);
            SWIG_fail;
        }
    }
    Py_DECREF(seq);
    $1 = &v;
}
%typemap(typecheck, precedence=SWIG_TYPECHECK_INT32_ARRAY) const std::vector<int>& {
    $1 = PySequence_Check($input) ? 1 : 0;
}
%typemap(out) const std::vector<int>& {
    $result = PyList_New($1->size());
    for (size_t i = 0; i < $1->size(); i++)
        PyList_SET_ITEM($result, i, PyLong_FromLong((*$1)[i]));
}
%typemap(in) unsigned long long {
    $1 = PyLong_AsUnsignedLongLong($input);
    if (PyErr_Occurred()) SWIG_fail;
}
%typemap(typecheck, precedence=SWIG_TYPECHECK_UINT64) unsigned long long {
    $1 = PyLong_Check($input) ? 1 : 0;
}
%typemap(out) unsigned long long {
    $result = PyLong_FromUnsignedLongLong($1);
}

namespace OpenMMMPC {

class MPCCollisionForce : public OpenMM::Force {
public:
    void setSlabGeometry(double center, double atomisticWidth, double bufferWidth);
    void setSphereGeometry(double centerX, double centerY, double centerZ, double radius, double bufferWidth);
    void setParticleWeights(const std::vector<double>& weights);
    bool usesGeometry() const;
    bool usesSlabGeometry() const;
    bool usesSphereGeometry() const;
    double getSlabCenter() const;
    std::vector<double> getSphereCenter() const;
    double getAtomisticWidth() const;
    double getAtomisticRadius() const;
    double getBufferWidth() const;
    const std::vector<double>& getParticleWeights() const;
    MPCCollisionForce(double cellSize, int collisionInterval, double rotationAngle, unsigned long long seed);
    double getCellSize() const;
    int getCollisionInterval() const;
    double getRotationAngle() const;
    unsigned long long getSeed() const;
    void setThermostat(bool enabled, double temperature);
    bool getThermostatEnabled() const;
    double getThermostatTemperature() const;
    void setOption(const std::string& name, bool value);
    bool getOption(const std::string& name) const;
    void setThermostatPasses(int passes);
    void setNonCollidingParticles(const std::vector<int>& indices);
    const std::vector<int>& getNonCollidingParticles() const;
    int getThermostatPasses() const;
    bool isThermostatPassStep(long long step) const;
    void setNumThreads(int numThreads);
    int getNumThreads() const;
    void updateParametersInContext(OpenMM::Context& context);
    std::vector<long long> getLastCollisionStats(OpenMM::Context& context) const;
    std::string getKernelName(OpenMM::Context& context) const;
    bool usesPeriodicBoundaryConditions() const;
    %extend {
        /** One collision on NumPy float64 arrays, in place (plugin/python/include/OpenMMMPCPython.h). */
        PyObject* collideInPlace(PyObject* positions, PyObject* velocities, PyObject* masses, PyObject* weights,
                                 double boxX, double boxY, double boxZ, long long collisionIndex, int numThreads,
                                 bool thermostatPass);
        static OpenMMMPC::MPCCollisionForce& cast(OpenMM::Force& force);
        static bool isinstance(OpenMM::Force& force);
    }
};

class BufferForce : public OpenMM::Force {
public:
    BufferForce(const std::vector<double>& table, double center, double atomisticWidth, double bufferWidth);
    void setTable(const std::vector<double>& table);
    const std::vector<double>& getTable() const;
    void setRemoveNetForce(bool remove);
    bool getRemoveNetForce() const;
    void setMotionCorrection(double time, double velocityX, double velocityY, double velocityZ);
    double getMotionCorrectionTime() const;
    std::vector<double> getRegionVelocity() const;
    void setMotionCorrectionTable(const std::vector<double>& field);
    const std::vector<double>& getMotionCorrectionTable() const;
    void setCoreReach(double reach);
    double getCoreReach() const;
    void setSlabGeometry(double center, double atomisticWidth, double bufferWidth);
    void setSphereGeometry(double centerX, double centerY, double centerZ, double radius, double bufferWidth);
    bool usesSphereGeometry() const;
    double getSlabCenter() const;
    std::vector<double> getSphereCenter() const;
    double getAtomisticWidth() const;
    double getAtomisticRadius() const;
    double getBufferWidth() const;
    void updateParametersInContext(OpenMM::Context& context);
    std::string getKernelName(OpenMM::Context& context) const;
    bool usesPeriodicBoundaryConditions() const;
    %extend {
        static OpenMMMPC::BufferForce& cast(OpenMM::Force& force);
        static bool isinstance(OpenMM::Force& force);
    }
};

class WeightedLJForce : public OpenMM::Force {
public:
    void setSlabGeometry(double center, double atomisticWidth, double bufferWidth);
    void setSphereGeometry(double centerX, double centerY, double centerZ, double radius, double bufferWidth);
    void setParticleWeights(const std::vector<double>& weights);
    bool usesGeometry() const;
    bool usesSlabGeometry() const;
    bool usesSphereGeometry() const;
    double getSlabCenter() const;
    std::vector<double> getSphereCenter() const;
    double getAtomisticWidth() const;
    double getAtomisticRadius() const;
    double getBufferWidth() const;
    const std::vector<double>& getParticleWeights() const;
    WeightedLJForce(double sigma, double epsilon, double cutoff, double skin);
    double getSigma() const;
    double getEpsilon() const;
    double getCutoff() const;
    double getSkin() const;
    void setCapDistance(double capDistance);
    double getCapDistance() const;
    void setNumThreads(int numThreads);
    int getNumThreads() const;
    void updateParametersInContext(OpenMM::Context& context);
    std::string getKernelName(OpenMM::Context& context) const;
    std::vector<double> getLastVirial(OpenMM::Context& context) const;
    bool usesPeriodicBoundaryConditions() const;
    void setSoluteParticles(const std::vector<int>& indices, const std::vector<double>& sigmas,
                            const std::vector<double>& epsilons);
    const std::vector<int>& getSoluteIndices() const;
    const std::vector<double>& getSoluteSigmas() const;
    const std::vector<double>& getSoluteEpsilons() const;
    %extend {
        static OpenMMMPC::WeightedLJForce& cast(OpenMM::Force& force);
        static bool isinstance(OpenMM::Force& force);
    }
};

class MPCStreamingIntegrator : public OpenMM::Integrator {
public:
    MPCStreamingIntegrator(double stepSize);
    void setReachMargin(double margin);
    double getReachMargin() const;
    void setMomentumRemoval(bool enabled);
    bool getMomentumRemoval() const;
    void setDebugChecks(bool enabled);
    bool getDebugChecks() const;
    void setForeignForcesOnSolute(bool enabled);
    bool getForeignForcesOnSolute() const;
    void setSoluteSystem(const OpenMM::System& system, const std::vector<int>& particles);
    bool hasSoluteSystem() const;
    const OpenMM::System& getSoluteSystem() const;
    const std::vector<int>& getSoluteSystemParticles() const;
    bool usesSoluteContext() const;
    void step(int steps);
    bool usesStreaming() const;
    int getNumActiveParticles() const;
    int getNumForcedParticles() const;
    long long getNumSelections() const;
    long long getNumViolations() const;
    %extend {
        static OpenMMMPC::MPCStreamingIntegrator& cast(OpenMM::Integrator& integrator);
        static bool isinstance(OpenMM::Integrator& integrator);
    }
};

bool hasWeightedLJKernel();

}
