#include "OpenMMMPCPython.h"
#include "MPCCollider.h"
#include "Parallel.h"
#include "internal/CollisionParams.h"
#include <exception>
#include <memory>
#include <mutex>
#include <string>

using namespace OpenMMMPC;

PyObject* openmmMpcExceptionType() {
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

namespace {

/** A C-contiguous float64 buffer of a Python object (e.g. a NumPy array), without a copy. */
struct DoubleBuffer {
    Py_buffer view;
    bool ok = false;
    DoubleBuffer(PyObject* obj, bool writable, const char* name) {
        int flags = PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | (writable ? PyBUF_WRITABLE : 0);
        if (PyObject_GetBuffer(obj, &view, flags) != 0) {
            PyErr_Clear();
            PyErr_Format(PyExc_TypeError, "%s: expected a C-contiguous%s float64 array", name, writable ? " writable" : "");
            return;
        }
        const std::string format = view.format == NULL ? "" : view.format;
        if (view.itemsize != 8 || (format != "d" && format != "<d" && format != "=d")) {
            PyBuffer_Release(&view);
            PyErr_Format(PyExc_TypeError, "%s: expected a float64 array", name);
            return;
        }
        ok = true;
    }
    ~DoubleBuffer() {
        if (ok)
            PyBuffer_Release(&view);
    }
    DoubleBuffer(const DoubleBuffer&) = delete;
    DoubleBuffer& operator=(const DoubleBuffer&) = delete;
    double* data() { return (double*) view.buf; }
    Py_ssize_t size() const { return view.len / 8; }
};

} // namespace

PyObject* OpenMMMPC_MPCCollisionForce_collideInPlace(MPCCollisionForce* self, PyObject* positions, PyObject* velocities,
                                                     PyObject* masses, PyObject* weights, double boxX, double boxY,
                                                     double boxZ, long long collisionIndex, int numThreads,
                                                     bool thermostatPass) {
    DoubleBuffer pos(positions, false, "positions");
    if (!pos.ok)
        return NULL;
    DoubleBuffer vel(velocities, true, "velocities");
    if (!vel.ok)
        return NULL;
    DoubleBuffer mass(masses, false, "masses");
    if (!mass.ok)
        return NULL;
    const Py_ssize_t n = mass.size();
    if (pos.size() != 3 * n || vel.size() != 3 * n) {
        PyErr_SetString(PyExc_ValueError, "positions, velocities: need shape (N, 3) with N = len(masses)");
        return NULL;
    }
    CollisionParams params = self->collisionParams();
    params.thermostatOnly = thermostatPass;
    const double* w = NULL;
    std::unique_ptr<DoubleBuffer> weightBuffer;
    if (!params.useGeometry) {
        if (weights == Py_None) {
            PyErr_SetString(PyExc_ValueError, "weights: required in per-particle mode");
            return NULL;
        }
        weightBuffer.reset(new DoubleBuffer(weights, false, "weights"));
        if (!weightBuffer->ok)
            return NULL;
        if (weightBuffer->size() != n) {
            PyErr_SetString(PyExc_ValueError, "weights: need N values");
            return NULL;
        }
        w = weightBuffer->data();
    }
    const double box[3] = {boxX, boxY, boxZ};
    CollisionStats stats;
    std::string error;
    Py_BEGIN_ALLOW_THREADS
    try {
        // one cached pool and collider (scratch memory) per process, used under a lock
        static std::mutex lock;
        static std::shared_ptr<Workers> pool;
        static MPCCollider collider;
        std::lock_guard<std::mutex> guard(lock);
        if (numThreads > 1 && threadCount(pool.get()) != numThreads)
            pool = makeWorkers(numThreads);
        stats = collider.collide(params, (int) n, pos.data(), vel.data(), mass.data(), w, box, collisionIndex,
                                 numThreads > 1 ? pool.get() : nullptr);
    }
    catch (std::exception& e) {
        error = e.what();
        if (error.empty())
            error = "collision failed";
    }
    Py_END_ALLOW_THREADS
    if (!error.empty()) {
        PyErr_SetString(openmmMpcExceptionType(), error.c_str());
        return NULL;
    }
    return Py_BuildValue("[LLLL]", stats.occupiedCells, stats.candidateCells, stats.collidedCells, stats.collidedParticles);
}

MPCCollisionForce& OpenMMMPC_MPCCollisionForce_cast(OpenMM::Force& force) {
    return dynamic_cast<MPCCollisionForce&>(force);
}

bool OpenMMMPC_MPCCollisionForce_isinstance(OpenMM::Force& force) {
    return dynamic_cast<MPCCollisionForce*>(&force) != NULL;
}

BufferForce& OpenMMMPC_BufferForce_cast(OpenMM::Force& force) {
    return dynamic_cast<BufferForce&>(force);
}

bool OpenMMMPC_BufferForce_isinstance(OpenMM::Force& force) {
    return dynamic_cast<BufferForce*>(&force) != NULL;
}

WeightedLJForce& OpenMMMPC_WeightedLJForce_cast(OpenMM::Force& force) {
    return dynamic_cast<WeightedLJForce&>(force);
}

bool OpenMMMPC_WeightedLJForce_isinstance(OpenMM::Force& force) {
    return dynamic_cast<WeightedLJForce*>(&force) != NULL;
}

MPCStreamingIntegrator& OpenMMMPC_MPCStreamingIntegrator_cast(OpenMM::Integrator& integrator) {
    return dynamic_cast<MPCStreamingIntegrator&>(integrator);
}

bool OpenMMMPC_MPCStreamingIntegrator_isinstance(OpenMM::Integrator& integrator) {
    return dynamic_cast<MPCStreamingIntegrator*>(&integrator) != NULL;
}
