// The dynamic batcher with the real runtime (the exported test model): batching, bounds, deadlines.
#include "pace/server/batcher.h"

#include <gtest/gtest.h>

#include <atomic>
#include <condition_variable>
#include <cstdio>
#include <future>
#include <map>
#include <mutex>
#include <thread>

namespace pace::server {
namespace {

std::unique_ptr<models::ForecasterRuntime> LoadRuntime() {
  models::RuntimeOptions o;
  o.model_dir = std::string(PACE_BINARY_DIR) + "/test_model/model";
  o.intra_op_threads = 1;
  o.precision = models::Precision::kFloat32;
  auto rt = models::ForecasterRuntime::Load(o);
  EXPECT_TRUE(rt.ok()) << rt.status().ToString();
  return rt.ok() ? *std::move(rt) : nullptr;
}

models::ForecastInput Input(int seed) {
  models::ForecastInput in;
  in.level1 = OccupancyGrid::Filled(240, 240, 0.1f, kUnknown);
  for (int r = 100; r < 140; ++r) {
    for (int c = 100 + seed; c < 180; ++c) in.level1.Set(r, c, kFree);
  }
  return in;
}

// Counts what reaches the real runtime, so tests can see which requests were computed and how batched.
struct CountingRun {
  models::ForecasterRuntime* runtime;
  std::atomic<int> calls{0};
  std::atomic<int> inputs{0};
  std::atomic<int> largest{0};
  StatusOr<std::vector<Forecast>> operator()(const std::vector<models::ForecastInput>& batch) {
    ++calls;
    inputs += static_cast<int>(batch.size());
    largest = std::max<int>(largest, static_cast<int>(batch.size()));
    return runtime->Run(batch);
  }
};

TEST(BatcherTest, RequestsArrivingTogetherRunInOneBatch) {
  auto rt = LoadRuntime();
  ASSERT_NE(rt, nullptr);
  CountingRun counter{rt.get()};
  BatcherOptions o;
  o.max_batch_size = 4;
  o.max_queue_delay_ms = 1000;  // long enough that the 4 submissions below land in the same batch
  Metrics metrics;
  auto b = Batcher::Create(
      o, [&](const auto& in) { return counter(in); }, &metrics);
  ASSERT_TRUE(b.ok());
  std::vector<std::promise<StatusOr<Forecast>>> results(4);
  for (int i = 0; i < 4; ++i) {
    BatchItem item;
    item.input = Input(i);
    item.done = [&results, i](StatusOr<Forecast> f) { results[i].set_value(std::move(f)); };
    ASSERT_TRUE((*b)->Submit(std::move(item)).ok());
  }
  for (int i = 0; i < 4; ++i) {
    StatusOr<Forecast> f = results[i].get_future().get();
    ASSERT_TRUE(f.ok()) << f.status().ToString();
    EXPECT_EQ(f->batch_size, 4u);  // the batch filled to max_batch_size, so it ran before the delay ran out
    EXPECT_GE(f->queue_ms, 0.0);
  }
  EXPECT_EQ(counter.calls.load(), 1);
  EXPECT_DOUBLE_EQ(metrics.MeanBatchSize(), 4.0);
}

TEST(BatcherTest, ExpiredRequestsAreNotComputed) {
  auto rt = LoadRuntime();
  ASSERT_NE(rt, nullptr);
  CountingRun counter{rt.get()};
  BatcherOptions o;
  o.max_batch_size = 2;
  o.max_queue_delay_ms = 50;
  auto b = Batcher::Create(
      o, [&](const auto& in) { return counter(in); }, nullptr);
  ASSERT_TRUE(b.ok());
  std::promise<StatusOr<Forecast>> expired, live;
  BatchItem late;
  late.input = Input(0);
  late.deadline = Clock::now() - std::chrono::milliseconds(1);  // already passed
  late.done = [&](StatusOr<Forecast> f) { expired.set_value(std::move(f)); };
  BatchItem fine;
  fine.input = Input(1);
  fine.done = [&](StatusOr<Forecast> f) { live.set_value(std::move(f)); };
  ASSERT_TRUE((*b)->Submit(std::move(late)).ok());
  ASSERT_TRUE((*b)->Submit(std::move(fine)).ok());
  EXPECT_EQ(expired.get_future().get().status().code(), StatusCode::kDeadlineExceeded);
  StatusOr<Forecast> f = live.get_future().get();
  ASSERT_TRUE(f.ok());
  EXPECT_EQ(f->batch_size, 1u);  // the expired one was dropped before the forward pass
  EXPECT_EQ(counter.inputs.load(), 1);
}

TEST(BatcherTest, CancelledRequestsAreNotComputed) {
  auto rt = LoadRuntime();
  ASSERT_NE(rt, nullptr);
  CountingRun counter{rt.get()};
  auto b = Batcher::Create(
      BatcherOptions{}, [&](const auto& in) { return counter(in); }, nullptr);
  ASSERT_TRUE(b.ok());
  std::promise<StatusOr<Forecast>> p;
  BatchItem item;
  item.input = Input(0);
  item.cancelled = [] { return true; };
  item.done = [&](StatusOr<Forecast> f) { p.set_value(std::move(f)); };
  ASSERT_TRUE((*b)->Submit(std::move(item)).ok());
  EXPECT_EQ(p.get_future().get().status().code(), StatusCode::kCancelled);
  EXPECT_EQ(counter.calls.load(), 0);
}

TEST(BatcherTest, FullQueueRefusesAtOnceAndShutdownDrains) {
  auto rt = LoadRuntime();
  ASSERT_NE(rt, nullptr);
  std::promise<void> release;
  std::shared_future<void> gate = release.get_future().share();
  // The first batch blocks on `gate`, so the queue behind it fills deterministically.
  std::atomic<bool> first{true};
  auto run = [&](const std::vector<models::ForecastInput>& in) {
    if (first.exchange(false)) gate.wait();
    return rt->Run(in);
  };
  BatcherOptions o;
  o.max_batch_size = 1;
  o.max_queue_delay_ms = 0;
  o.queue_capacity = 2;
  Metrics metrics;
  auto b = Batcher::Create(o, run, &metrics);
  ASSERT_TRUE(b.ok());
  std::atomic<int> ok{0};
  auto submit = [&] {
    BatchItem item;
    item.input = Input(0);
    item.done = [&](StatusOr<Forecast> f) { ok += f.ok(); };
    return (*b)->Submit(std::move(item));
  };
  ASSERT_TRUE(submit().ok());                            // taken by the worker (blocked in run)...
  while ((*b)->depth() != 0) std::this_thread::yield();  // ...once it has left the queue
  ASSERT_TRUE(submit().ok());                            // queued: 1
  ASSERT_TRUE(submit().ok());                            // queued: 2 = capacity
  Status refused = submit();
  EXPECT_EQ(refused.code(), StatusCode::kResourceExhausted);
  EXPECT_NE(refused.message().find("server overloaded"), std::string::npos);
  release.set_value();
  (*b)->Shutdown();  // drains: all three accepted requests are computed
  EXPECT_EQ(ok.load(), 3);
  EXPECT_EQ(submit().code(), StatusCode::kUnavailable);
}

// Submits inputs 0..n-1, each counting a successful answer into `ok`; every submission must be accepted.
void SubmitCounted(Batcher& b, int n, std::atomic<int>& ok) {
  for (int i = 0; i < n; ++i) {
    BatchItem item;
    item.input = Input(i);
    item.done = [&ok](StatusOr<Forecast> f) { ok += f.ok(); };
    ASSERT_TRUE(b.Submit(std::move(item)).ok()) << "submission " << i;
  }
}

// Drain fires a batch that would otherwise wait out its 1 s fill delay: `run` records when it is entered,
// and it must be entered while the first Drain (50 ms) is waiting, long before the delay. A Drain that did
// nothing would leave `run` unentered and fail the first check.
TEST(BatcherTest, DrainRunsWhatIsQueuedWithoutWaitingForTheBatchToFill) {
  auto rt = LoadRuntime();
  ASSERT_NE(rt, nullptr);
  std::promise<void> release;
  std::shared_future<void> gate = release.get_future().share();
  std::atomic<bool> block{true};
  std::atomic<int> entered{0};
  std::atomic<int> batch_size{0};
  auto run = [&](const std::vector<models::ForecastInput>& in) {
    if (entered.fetch_add(1) == 0) batch_size = static_cast<int>(in.size());
    if (block.load()) gate.wait();
    return rt->Run(in);
  };
  BatcherOptions o;
  o.max_batch_size = 8;
  o.max_queue_delay_ms = 1000;  // without Drain the two requests below would wait a full second
  Metrics metrics;
  auto b = Batcher::Create(o, run, &metrics);
  ASSERT_TRUE(b.ok());
  entered = 0;  // warm-up passes ran through `run` too
  std::atomic<int> ok{0};
  const auto submitted = Clock::now();
  SubmitCounted(**b, 2, ok);
  // The batch is held in `run`: Drain must report that it is not idle when its deadline passes...
  EXPECT_FALSE((*b)->Drain(Clock::now() + std::chrono::milliseconds(50)));
  const auto after_first_drain = Clock::now();
  EXPECT_EQ(entered.load(), 1) << "Drain did not fire the waiting batch";
  EXPECT_EQ(batch_size.load(), 2);  // both requests in the one batch Drain fired
  if (after_first_drain - submitted >= std::chrono::milliseconds(900)) {
    std::printf("note: the machine stalled past the fill delay; the check above proves nothing this run\n");
  }
  EXPECT_EQ(ok.load(), 0);
  // ...and once released, return with both answered.
  block = false;
  release.set_value();
  EXPECT_TRUE((*b)->Drain(Clock::now() + std::chrono::seconds(60)));
  EXPECT_EQ(ok.load(), 2);
  EXPECT_TRUE((*b)->Drain(Clock::now()));  // idle already: true at once
  EXPECT_TRUE(
      (*b)
          ->Submit(BatchItem{
              Input(0), Clock::time_point::max(), nullptr, [&](StatusOr<Forecast> f) { ok += f.ok(); }, {}})
          .ok());  // still accepts after a drain
  (*b)->Shutdown();
  EXPECT_EQ(ok.load(), 3);
}

// With two workers two batches are computed at the same time: each run waits (up to 60 s) until the other
// has started too. With one worker the second could only start after the first returned.
TEST(BatcherTest, TwoWorkersComputeTwoBatchesAtOnce) {
  auto rt = LoadRuntime();
  ASSERT_NE(rt, nullptr);
  std::mutex mu;
  std::condition_variable cv;
  int inside = 0, most_inside = 0;
  auto run = [&](const std::vector<models::ForecastInput>& in) {
    {
      std::unique_lock<std::mutex> lock(mu);
      most_inside = std::max(most_inside, ++inside);
      cv.notify_all();
      cv.wait_for(lock, std::chrono::seconds(60), [&] { return most_inside >= 2; });
      --inside;
    }
    return rt->Run(in);
  };
  BatcherOptions o;
  o.max_batch_size = 1;
  o.workers = 2;
  auto b = Batcher::Create(o, run, nullptr);
  ASSERT_TRUE(b.ok());
  std::atomic<int> ok{0};
  SubmitCounted(**b, 2, ok);
  EXPECT_TRUE((*b)->Drain(Clock::now() + std::chrono::seconds(120)));
  EXPECT_EQ(ok.load(), 2);
  EXPECT_EQ(most_inside, 2);
  (*b)->Shutdown();
  o.workers = 0;
  EXPECT_EQ(Batcher::Create(o, run, nullptr).status().message(), "workers = 0 must be in 1..64");
}

// Warm-up: with 2 workers, max batch 3 and 2 rounds, Create returns after exactly 2 x 3 x 2 = 12 passes,
// each worker (not the calling thread) running the sizes 1, 2, 3, 1, 2, 3 in that order.
TEST(BatcherTest, WarmupRunsEveryBatchSizeOnEveryWorkerBeforeCreateReturns) {
  auto rt = LoadRuntime();
  ASSERT_NE(rt, nullptr);
  std::mutex mu;
  std::map<std::thread::id, std::vector<int>> sizes;
  auto run = [&](const std::vector<models::ForecastInput>& in) {
    {
      std::lock_guard<std::mutex> lock(mu);
      sizes[std::this_thread::get_id()].push_back(static_cast<int>(in.size()));
    }
    return rt->Run(in);
  };
  BatcherOptions o;
  o.max_batch_size = 3;
  o.workers = 2;
  o.warmup_rounds = 2;
  auto b = Batcher::Create(o, run, nullptr);
  ASSERT_TRUE(b.ok()) << b.status().ToString();
  {
    std::lock_guard<std::mutex> lock(mu);
    ASSERT_EQ(sizes.size(), 2u);
    EXPECT_EQ(sizes.count(std::this_thread::get_id()), 0u);
    for (const auto& [id, seq] : sizes) EXPECT_EQ(seq, (std::vector<int>{1, 2, 3, 1, 2, 3}));
  }
  std::atomic<int> ok{0};
  SubmitCounted(**b, 1, ok);
  EXPECT_TRUE((*b)->Drain(Clock::now() + std::chrono::seconds(120)));
  EXPECT_EQ(ok.load(), 1);
  std::lock_guard<std::mutex> lock(mu);
  int passes = 0;
  for (const auto& [id, seq] : sizes) passes += static_cast<int>(seq.size());
  EXPECT_EQ(passes, 13);  // the 12 warm-up passes and the one request
}

TEST(BatcherTest, FailedWarmupFailsCreateWithTheModelsError) {
  BatcherOptions o;
  o.max_batch_size = 2;
  o.workers = 2;
  o.warmup_rounds = 1;
  using Result = StatusOr<std::vector<Forecast>>;
  const auto out_of_memory = [](const auto&) { return Result(InternalError("out of memory")); };
  auto b = Batcher::Create(o, out_of_memory, nullptr);
  EXPECT_EQ(b.status().code(), StatusCode::kInternal);
  EXPECT_EQ(b.status().message(), "batcher warm-up at batch size 1: out of memory");
  o.warmup_rounds = 101;
  const auto empty = [](const auto& in) { return Result(std::vector<Forecast>(in.size())); };
  EXPECT_EQ(Batcher::Create(o, empty, nullptr).status().message(), "warmup_rounds = 101 must be in 0..100");
}

TEST(BatcherTest, BadOptions) {
  BatcherOptions o;
  o.max_batch_size = 0;
  auto b = Batcher::Create(
      o, [](const auto&) { return StatusOr<std::vector<Forecast>>(std::vector<Forecast>{}); }, nullptr);
  EXPECT_EQ(b.status().message(), "max_batch_size = 0 must be in 1..256");
}

}  // namespace
}  // namespace pace::server
