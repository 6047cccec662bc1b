#ifndef OPENMM_MPC_PARALLEL_H_
#define OPENMM_MPC_PARALLEL_H_

// The one way the CPU kernels run work on threads: OpenMM's own ThreadPool, driven so that the
// phases of one force evaluation do not each pay for waking the workers.

#include "openmm/internal/ThreadPool.h"
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <exception>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>
#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#endif

namespace OpenMMMPC {

/**
 * A team of ``threads`` threads: the caller and threads - 1 workers of an OpenMM::ThreadPool.
 *
 * run(f) calls f(0, n) on the caller and f(i, n), i = 1 ... n-1, on the workers, and returns when
 * all are done. A phase of a force evaluation lasts tens of microseconds on a small system, and
 * the next one follows within microseconds, so waking the pool's workers (which block on a
 * condition variable) for each phase would cost as much as the phase. Instead one pool task
 * stays on the workers while phases keep coming: they spin for the next phase for up to
 * lingerTime, then the task ends and the workers go back to blocking in the pool; the next run()
 * after that starts a new task. The caller takes a share of every phase rather than waiting.
 * The kernels of a process share one team per size (makeWorkers), so that a phase never waits for a
 * core that another team's lingering workers hold; run() takes the team for one phase at a time, and
 * a phase that itself calls run() has its inner phase run in turn on its own thread.
 */
class Workers {
public:
    explicit Workers(int threads) : numThreads(std::max(1, threads)), lastRun(std::max(0, threads - 1), 0u) {
        if (numThreads > 1)
            pool.reset(new OpenMM::ThreadPool(numThreads - 1));
    }
    ~Workers() {
        int open = OPEN;
        if (taskRunning) {
            gate.compare_exchange_strong(open, CLOSED); // else the task is leaving already
            pool->waitForThreads();
        }
    }
    Workers(const Workers&) = delete;
    Workers& operator=(const Workers&) = delete;

    int size() const { return numThreads; }

    void run(const std::function<void(int, int)>& f) {
        if (numThreads == 1 || insidePhase()) {
            for (int thread = 0; thread < numThreads; thread++)
                f(thread, numThreads);
            return;
        }
        std::lock_guard<std::mutex> phaseLock(runLock); // callers on other threads wait their turn
        job = &f;
        error = nullptr;
        pending.store(numThreads - 1, std::memory_order_relaxed);
        posted.fetch_add(1, std::memory_order_relaxed);
        int open = OPEN;
        // Workers still in the task take the phase; if they have left (or never came), start a task.
        if (!(taskRunning && gate.compare_exchange_strong(open, BUSY, std::memory_order_acq_rel))) {
            if (taskRunning)
                pool->waitForThreads();
            gate.store(BUSY, std::memory_order_release);
            taskRunning = true;
            pool->execute([this](OpenMM::ThreadPool&, int worker) { linger(worker); });
        }
        guarded(f, 0);
        for (int spin = 0; gate.load(std::memory_order_acquire) == BUSY; ++spin)
            relax(spin);
        if (error)
            std::rethrow_exception(error);
    }

private:
    enum { OPEN, BUSY, CLOSED };
    static constexpr std::chrono::microseconds lingerTime{50};

    static void relax(int spin) {
        if (spin < 2048) {
#if defined(__x86_64__) || defined(__i386__)
            _mm_pause();
#endif
        }
        else
            std::this_thread::yield(); // a long phase: leave the core to whoever needs it
    }

    /** True on a thread that is running a phase of some team. */
    static bool& insidePhase() {
        static thread_local bool inside = false;
        return inside;
    }

    void guarded(const std::function<void(int, int)>& f, int thread) {
        struct Mark { // set while the phase runs, also when it throws
            Mark() { insidePhase() = true; }
            ~Mark() { insidePhase() = false; }
        } mark;
        try {
            f(thread, numThreads);
        }
        catch (...) {
            std::lock_guard<std::mutex> lock(errorLock);
            if (!error)
                error = std::current_exception();
        }
    }

    // The pool task of worker ``worker`` (0-based): run each posted phase as thread worker + 1.
    void linger(int worker) {
        // The last phase this worker ran, kept across tasks, so that no worker runs a phase twice
        // whenever the pool starts this body (a phase counted twice would release the caller early).
        unsigned& seen = lastRun[worker];
        while (true) {
            auto since = std::chrono::steady_clock::now();
            int state;
            for (int spin = 0;; ++spin) {
                state = gate.load(std::memory_order_acquire);
                if (state == CLOSED || (state == BUSY && posted.load(std::memory_order_acquire) != seen))
                    break;
                if (state == OPEN && worker == 0 && (spin & 63) == 63 &&
                    std::chrono::steady_clock::now() - since > lingerTime) {
                    int open = OPEN; // no phase for a while: end the task (the caller may race us to it)
                    if (gate.compare_exchange_strong(open, CLOSED, std::memory_order_acq_rel))
                        return;
                }
#if defined(__x86_64__) || defined(__i386__)
                _mm_pause();
#endif
            }
            if (state == CLOSED)
                return;
            seen = posted.load(std::memory_order_acquire);
            guarded(*job, worker + 1);
            if (pending.fetch_sub(1, std::memory_order_acq_rel) == 1)
                gate.store(OPEN, std::memory_order_release); // the phase is done; the caller returns
        }
    }

    const int numThreads;
    std::unique_ptr<OpenMM::ThreadPool> pool;
    bool taskRunning = false;
    const std::function<void(int, int)>* job = nullptr;
    std::atomic<int> gate{CLOSED};
    std::atomic<unsigned> posted{0};
    std::atomic<int> pending{0};
    std::vector<unsigned> lastRun; // per worker, written by that worker only
    std::mutex errorLock, runLock;
    std::exception_ptr error;
};

/** The part [begin, end) of ``count`` items that thread ``thread`` of ``numThreads`` handles. */
template <class Index>
inline void threadRange(Index count, int thread, int numThreads, Index& begin, Index& end) {
    begin = (Index) ((int64_t) count * thread / numThreads);
    end = (Index) ((int64_t) count * (thread + 1) / numThreads);
}

/** Threads that share a task (1 without a team). */
inline int threadCount(Workers* workers) {
    return workers == nullptr ? 1 : workers->size();
}

/** Run f(threadIndex, numThreads) on the team, or inline without one. */
inline void parallel(Workers* workers, const std::function<void(int, int)>& f) {
    if (workers == nullptr)
        f(0, 1);
    else
        workers->run(f);
}

/** body(begin, end) on each thread's part of [0, count) (threadRange), inline without a team. */
template <class Index, class F>
inline void parallelRanges(Workers* workers, Index count, F&& body) {
    parallel(workers, [&](int thread, int numThreads) {
        Index begin, end;
        threadRange(count, thread, numThreads, begin, end);
        body(begin, end);
    });
}

/** The process's team of ``threads`` threads in all (shared by every kernel that asks for that size,
 *  and kept while one holds it), or none for one thread. */
inline std::shared_ptr<Workers> makeWorkers(int threads) {
    if (threads <= 1)
        return nullptr;
    static std::mutex registryLock;
    static std::map<int, std::weak_ptr<Workers> > teams;
    std::lock_guard<std::mutex> lock(registryLock);
    std::shared_ptr<Workers> team = teams[threads].lock();
    if (!team) {
        team = std::make_shared<Workers>(threads);
        teams[threads] = team;
    }
    return team;
}

} // namespace OpenMMMPC

#endif
