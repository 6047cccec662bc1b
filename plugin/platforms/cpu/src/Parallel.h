#ifndef OPENMM_MPC_PARALLEL_H_
#define OPENMM_MPC_PARALLEL_H_

// The one way the CPU kernels run work on threads: OpenMM's own ThreadPool.

#include "openmm/internal/ThreadPool.h"
#include <algorithm>
#include <exception>
#include <functional>
#include <mutex>

namespace OpenMMMPC {

inline int threadCount(OpenMM::ThreadPool* pool) {
    return pool == nullptr ? 1 : std::max(1, pool->getNumThreads());
}

/**
 * Run f(threadIndex, numThreads) on every thread of the pool, or inline without one. An exception
 * thrown on a worker would end the process; the first one is rethrown here instead.
 */
inline void parallel(OpenMM::ThreadPool* pool, const std::function<void(int, int)>& f) {
    const int n = threadCount(pool);
    if (n == 1) {
        f(0, 1);
        return;
    }
    std::exception_ptr error;
    std::mutex errorLock;
    pool->execute([&](OpenMM::ThreadPool&, int thread) {
        try {
            f(thread, n);
        }
        catch (...) {
            std::lock_guard<std::mutex> guard(errorLock);
            if (!error)
                error = std::current_exception();
        }
    });
    pool->waitForThreads();
    if (error)
        std::rethrow_exception(error);
}

} // namespace OpenMMMPC

#endif
