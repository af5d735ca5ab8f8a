// A small persistent pool for the planner's rollout phase.
//
// Run(tasks, fn, ctx) calls fn(ctx, i) for every i in [0, tasks) and returns when all are done. Task i
// always runs on thread i % threads (the caller is thread 0), so the split never depends on scheduling;
// the planner's tasks write disjoint rows, so results do not depend on it either. One lock round-trip
// per Run, none per task; no allocation after construction.
//
// Threading: Run must be called from one thread at a time (the planner's owner).
#pragma once

#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <thread>
#include <vector>

namespace pace::planner::internal {

class ThreadPool {
 public:
  using TaskFn = void (*)(void* ctx, int task);

  explicit ThreadPool(int threads);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int threads() const { return threads_; }
  void Run(int tasks, TaskFn fn, void* ctx);

 private:
  void WorkerLoop(int index);

  const int threads_;
  std::mutex mu_;
  std::condition_variable start_cv_;
  std::condition_variable done_cv_;
  uint64_t generation_ = 0;
  int pending_ = 0;
  bool stop_ = false;
  int tasks_ = 0;
  TaskFn fn_ = nullptr;
  void* ctx_ = nullptr;
  std::vector<std::thread> workers_;
};

}  // namespace pace::planner::internal
