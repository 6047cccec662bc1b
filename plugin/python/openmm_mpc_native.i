%module(package="openmm_mpc.native") openmm_mpc_native

%{
#define NPY_NO_DEPRECATED_API NPY_1_7_API_VERSION
#include <numpy/arrayobject.h>
#include <string>

/** NumPy's C API for OpenMM's typemaps (as in OpenMM's own header.i). */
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
#include "MPCForces.h"
#include "MPCCollision.h"
#include "OpenMM.h"
#include "OpenMMAmoeba.h"
#include "OpenMMDrude.h"
#include "openmm/RPMDIntegrator.h"
#include "openmm/RPMDMonteCarloBarostat.h"
#include "openmm/internal/ThreadPool.h"
#include <memory>
#include <mutex>
#include <string>
#include <exception>
#include <stdexcept>
#include <vector>

static PyObject* openmmMpcExceptionType() {
    static PyObject* type = NULL;
    if (type == NULL) {
        PyObject* module = PyImport_ImportModule("openmm");
        if (module != NULL) {
            type = PyObject_GetAttrString(module, "OpenMMException");
            Py_DECREF(module);
        }
        if (type == NULL) {
            PyErr_Clear();
            type = PyExc_RuntimeError;
        }
    }
    return type;
}

/** A C-contiguous float64 buffer of a Python object (e.g. a NumPy array). */
struct MPCDoubleBuffer {
    Py_buffer view;
    bool ok;
    MPCDoubleBuffer(PyObject* obj, bool writable, const char* name) : ok(false) {
        int flags = PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | (writable ? PyBUF_WRITABLE : 0);
        if (PyObject_GetBuffer(obj, &view, flags) != 0) {
            PyErr_Clear();
            PyErr_Format(PyExc_TypeError, "%s: expected a C-contiguous%s float64 array", name, writable ? " writable" : "");
            return;
        }
        if (view.itemsize != 8 || view.format == NULL || (std::string(view.format) != "d" && std::string(view.format) != "<d" && std::string(view.format) != "=d")) {
            PyBuffer_Release(&view);
            PyErr_Format(PyExc_TypeError, "%s: expected a float64 array", name);
            return;
        }
        ok = true;
    }
    ~MPCDoubleBuffer() {
        if (ok)
            PyBuffer_Release(&view);
    }
    double* data() { return (double*) view.buf; }
    Py_ssize_t size() const { return view.len / 8; }
};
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

%init %{
    OpenMMMPC::registerSerializationProxies();
%}

namespace OpenMMMPC {

class MPCCollisionForce : public OpenMM::Force {
public:
    void setSlabGeometry(double center, double atomisticWidth, double bufferWidth);
    void setParticleWeights(const std::vector<double>& weights);
    bool usesSlabGeometry() const;
    double getSlabCenter() const;
    double getAtomisticWidth() const;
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
    void setThermostatBufferCells(bool enabled);
    bool getThermostatBufferCells() const;
    void setThermostatAtomisticCells(bool enabled);
    bool getThermostatAtomisticCells() const;
    void setThermostatPasses(int passes);
    int getThermostatPasses() const;
    bool isThermostatPassStep(long long step) const;
    void setNumThreads(int numThreads);
    int getNumThreads() const;
    void updateParametersInContext(OpenMM::Context& context);
    std::vector<long long> getLastCollisionStats(OpenMM::Context& context) const;
    std::vector<double> collide(const std::vector<double>& positions, const std::vector<double>& velocities,
                                const std::vector<double>& masses, const std::vector<double>& boxLengths,
                                long long collisionIndex, int numThreads = 1) const;
    bool usesPeriodicBoundaryConditions() const;
    %extend {
        /**
         * One collision on NumPy float64 arrays, in place: positions (N,3), velocities (N,3) overwritten,
         * masses (N,), weights (N,) or None (slab mode: ignored), box 3 lengths. Returns
         * [occupied, candidate, collided cells, collided particles].
         */
        PyObject* collideInPlace(PyObject* positions, PyObject* velocities, PyObject* masses, PyObject* weights,
                                 double boxX, double boxY, double boxZ, long long collisionIndex, int numThreads,
                                 bool thermostatPass) {
            MPCDoubleBuffer pos(positions, false, "positions");
            if (!pos.ok) return NULL;
            MPCDoubleBuffer vel(velocities, true, "velocities");
            if (!vel.ok) return NULL;
            MPCDoubleBuffer mass(masses, false, "masses");
            if (!mass.ok) return NULL;
            Py_ssize_t n = mass.size();
            if (pos.size() != 3 * n || vel.size() != 3 * n) {
                PyErr_SetString(PyExc_ValueError, "positions, velocities: need shape (N, 3) with N = len(masses)");
                return NULL;
            }
            OpenMMMPC::CollisionParams params = self->collisionParams();
            params.thermostatOnly = thermostatPass;
            const double* w = NULL;
            MPCDoubleBuffer* wbuf = NULL;
            if (!params.useGeometry) {
                if (weights == Py_None) {
                    PyErr_SetString(PyExc_ValueError, "weights: required in per-particle mode");
                    return NULL;
                }
                wbuf = new MPCDoubleBuffer(weights, false, "weights");
                if (!wbuf->ok) { delete wbuf; return NULL; }
                if (wbuf->size() != n) { delete wbuf; PyErr_SetString(PyExc_ValueError, "weights: need N values"); return NULL; }
                w = wbuf->data();
            }
            const double box[3] = {boxX, boxY, boxZ};
            OpenMMMPC::CollisionStats stats;
            std::string error;
            Py_BEGIN_ALLOW_THREADS
            try {
                // one cached pool and collider (scratch memory) per process, used under a lock
                static std::mutex lock;
                static std::unique_ptr<OpenMM::ThreadPool> pool;
                static OpenMMMPC::MPCCollider collider;
                std::lock_guard<std::mutex> guard(lock);
                if (numThreads > 1 && (pool == nullptr || pool->getNumThreads() != numThreads))
                    pool.reset(new OpenMM::ThreadPool(numThreads));
                stats = collider.collide(params, (int) n, pos.data(), vel.data(), mass.data(), w, box, collisionIndex,
                                         numThreads > 1 ? pool.get() : nullptr);
            }
            catch (std::exception& e) {
                error = e.what();
                if (error.empty()) error = "collision failed";
            }
            Py_END_ALLOW_THREADS
            delete wbuf;
            if (!error.empty()) {
                PyErr_SetString(openmmMpcExceptionType(), error.c_str());
                return NULL;
            }
            return Py_BuildValue("[LLLL]", stats.occupiedCells, stats.candidateCells, stats.collidedCells, stats.collidedParticles);
        }
        static OpenMMMPC::MPCCollisionForce& cast(OpenMM::Force& force) {
            return dynamic_cast<OpenMMMPC::MPCCollisionForce&>(force);
        }
        static bool isinstance(OpenMM::Force& force) {
            return dynamic_cast<OpenMMMPC::MPCCollisionForce*>(&force) != NULL;
        }
    }
};

class BufferForce : public OpenMM::Force {
public:
    BufferForce(const std::vector<double>& table, double center, double atomisticWidth, double bufferWidth);
    void setTable(const std::vector<double>& table);
    const std::vector<double>& getTable() const;
    double getSlabCenter() const;
    double getAtomisticWidth() const;
    double getBufferWidth() const;
    void updateParametersInContext(OpenMM::Context& context);
    bool usesPeriodicBoundaryConditions() const;
    %extend {
        static OpenMMMPC::BufferForce& cast(OpenMM::Force& force) {
            return dynamic_cast<OpenMMMPC::BufferForce&>(force);
        }
        static bool isinstance(OpenMM::Force& force) {
            return dynamic_cast<OpenMMMPC::BufferForce*>(&force) != NULL;
        }
    }
};

class WeightedLJForce : public OpenMM::Force {
public:
    void setSlabGeometry(double center, double atomisticWidth, double bufferWidth);
    void setParticleWeights(const std::vector<double>& weights);
    bool usesSlabGeometry() const;
    double getSlabCenter() const;
    double getAtomisticWidth() const;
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
    std::vector<double> getLastVirial(OpenMM::Context& context) const;
    bool usesPeriodicBoundaryConditions() const;
    %extend {
        static OpenMMMPC::WeightedLJForce& cast(OpenMM::Force& force) {
            return dynamic_cast<OpenMMMPC::WeightedLJForce&>(force);
        }
        static bool isinstance(OpenMM::Force& force) {
            return dynamic_cast<OpenMMMPC::WeightedLJForce*>(&force) != NULL;
        }
    }
};

bool hasWeightedLJKernel();

}
