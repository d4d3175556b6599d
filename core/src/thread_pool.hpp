// thread_pool.hpp - a small fork-join pool of std::threads (internal to mppi_core).
//
// run(fn, ctx, ntasks) hands tasks 0..ntasks-1 to the workers and the calling
// thread (dynamic assignment through an atomic counter) and returns when all
// are done. No allocation per dispatch (a plain function pointer and a
// context pointer), only std::atomic and std::mutex/condition_variable, so
// ThreadSanitizer understands every synchronisation. Callers must make results
// independent of which thread ran which task (the optimizer writes each task's
// output to its own slot and reduces in a fixed order afterwards).
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace mppi {

class ThreadPool {
 public:
  /// fn(ctx, task, worker): worker in [0, size()); 0 is the calling thread.
  using TaskFn = void (*)(void* ctx, int task, int worker);

  /// threads == 0: std::thread::hardware_concurrency(). The pool starts
  /// threads - 1 workers; the caller of run() is worker 0.
  explicit ThreadPool(int threads);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int size() const { return static_cast<int>(workers_.size()) + 1; }

  /// Runs every task once; returns when all have finished. Not reentrant.
  /// A task that throws, on any thread, makes run() rethrow that exception
  /// (the first one) on the calling thread once every worker has left the
  /// job; the tasks no thread had started by then are skipped.
  void run(TaskFn fn, void* ctx, int ntasks);

 private:
  void worker_main(int index);
  void drain(int worker);

  std::vector<std::thread> workers_;
  TaskFn fn_ = nullptr;
  void* ctx_ = nullptr;
  int ntasks_ = 0;
  std::atomic<int> next_{0};
  std::atomic<int> pending_{0};          // workers still inside the current job
  std::atomic<std::uint64_t> generation_{0};
  std::atomic<bool> stop_{false};
  std::atomic<bool> failed_{false};  // a task threw in the current job
  std::exception_ptr error_;         // written once per job by the first failing task
  std::atomic<int> sleepers_{0};
  std::mutex mutex_;
  std::condition_variable wake_;
  std::condition_variable done_;
};

}  // namespace mppi
