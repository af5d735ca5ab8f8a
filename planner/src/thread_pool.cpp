#include "internal/thread_pool.h"

namespace pace::planner::internal {

ThreadPool::ThreadPool(int threads) : threads_(threads < 1 ? 1 : threads) {
  workers_.reserve(static_cast<size_t>(threads_ - 1));
  for (int i = 1; i < threads_; ++i) workers_.emplace_back([this, i] { WorkerLoop(i); });
}

ThreadPool::~ThreadPool() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
  }
  start_cv_.notify_all();
  for (std::thread& t : workers_) t.join();
}

void ThreadPool::Run(int tasks, TaskFn fn, void* ctx) {
  if (threads_ == 1 || tasks <= 1) {
    for (int i = 0; i < tasks; ++i) fn(ctx, i);
    return;
  }
  {
    std::lock_guard<std::mutex> lock(mu_);
    tasks_ = tasks;
    fn_ = fn;
    ctx_ = ctx;
    pending_ = threads_ - 1;
    ++generation_;
  }
  start_cv_.notify_all();
  for (int i = 0; i < tasks; i += threads_) fn(ctx, i);
  std::unique_lock<std::mutex> lock(mu_);
  done_cv_.wait(lock, [this] { return pending_ == 0; });
}

void ThreadPool::WorkerLoop(int index) {
  uint64_t seen = 0;
  while (true) {
    int tasks;
    TaskFn fn;
    void* ctx;
    {
      std::unique_lock<std::mutex> lock(mu_);
      start_cv_.wait(lock, [&] { return stop_ || generation_ != seen; });
      if (stop_) return;
      seen = generation_;
      tasks = tasks_;
      fn = fn_;
      ctx = ctx_;
    }
    for (int i = index; i < tasks; i += threads_) fn(ctx, i);
    {
      std::lock_guard<std::mutex> lock(mu_);
      if (--pending_ == 0) done_cv_.notify_one();
    }
  }
}

}  // namespace pace::planner::internal
