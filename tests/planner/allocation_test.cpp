// Replaces the global allocation functions with counting ones, so this is its own executable.
#include <gtest/gtest.h>

// The replacement operator new / delete below pair malloc with free by construction; GCC's
// mismatched-new-delete check sees only "free on a pointer from operator new" once they are inlined.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
#endif

#include <atomic>
#include <cstdlib>
#include <new>

#include "pace/planner/log_mppi.h"
#include "pace/planner/presets.h"

namespace {
std::atomic<long> g_allocations{0};  // operator new calls
std::atomic<long> g_mallocs{0};      // malloc-family calls (Eigen allocates with malloc)
}  // namespace

// Eigen's heap arrays come from malloc, so malloc is counted too where that can be done safely: glibc,
// and not under AddressSanitizer (which owns malloc itself; there only operator new is counted).
#if defined(__GLIBC__) && !defined(__SANITIZE_ADDRESS__)
#define PACE_COUNT_MALLOC 1
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
void* malloc(std::size_t n) {
  g_mallocs.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(n);
}
void* calloc(std::size_t n, std::size_t m) {
  g_mallocs.fetch_add(1, std::memory_order_relaxed);
  return __libc_calloc(n, m);
}
void* realloc(void* p, std::size_t n) {
  g_mallocs.fetch_add(1, std::memory_order_relaxed);
  return __libc_realloc(p, n);
}
void* aligned_alloc(std::size_t a, std::size_t n) {
  g_mallocs.fetch_add(1, std::memory_order_relaxed);
  return __libc_memalign(a, n);
}
int posix_memalign(void** out, std::size_t a, std::size_t n) {
  g_mallocs.fetch_add(1, std::memory_order_relaxed);
  *out = __libc_memalign(a, n);
  return *out ? 0 : 12;  // ENOMEM
}
}
#endif

void* operator new(std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
void* operator new(std::size_t n, std::align_val_t a) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  const std::size_t al = static_cast<std::size_t>(a);
  if (void* p = std::aligned_alloc(al, (n + al - 1) / al * al)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n, std::align_val_t a) { return operator new(n, a); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

namespace pace::planner {
namespace {

// Counts operator new and (where enabled) malloc across 20 Plan() calls after one warm-up call, and checks
// the batch buffers never move.
void ExpectNoAllocationAcrossIterations(int threads, const char* preset = nullptr) {
  OccupancyGrid g = OccupancyGrid::Filled(240, 240, 0.1f, kFree);
  for (int r = 100; r < 140; ++r) g.Set(r, 170, kOccupied);
  for (int r = 0; r < 240; ++r) g.Set(r, 200, kUnknown);  // the braking term looks up unknown cells too
  const Costmap map = *Costmap::FromGrids(g, nullptr, CostmapConfig{});
  PlannerConfig cfg;
  cfg.num_threads = threads;
  cfg.model.accel_max_mps2 = 3.0;
  cfg.model.decel_max_mps2 = 3.0;
  if (preset != nullptr) FindRobotPreset(preset)->ApplyTo(cfg, 3.0);
  auto planner = LogMppiPlanner::Create(cfg);
  ASSERT_TRUE(planner.ok());
  PlanResult result;
  const Subgoals goals{{9.0, 0.0}, Eigen::Vector2d(10.0, 3.0)};
  // Warm-up: the first call sizes result's vectors.
  ASSERT_TRUE((*planner)->Plan({}, map, goals, &result).ok());
  const float* costs_before = (*planner)->last_costs().data();
  const long before = g_allocations.load();
  const long mallocs_before = g_mallocs.load();
  Pose2D pose;
  for (int i = 0; i < 20; ++i) {
    pose = StepUnicycle(pose, result.command, 0.1);
    ASSERT_TRUE((*planner)->Plan({pose, result.command, result.control.steer}, map, goals, &result).ok());
  }
  EXPECT_EQ(g_allocations.load() - before, 0) << "operator new called inside Plan()";
  EXPECT_EQ(g_mallocs.load() - mallocs_before, 0) << "malloc called inside Plan()";
  EXPECT_EQ((*planner)->last_costs().data(), costs_before);
}

TEST(AllocationTest, CounterSeesAllocations) {
  // The counter is live: a vector allocation is seen (so the zero below means something).
  const long before = g_allocations.load();
  auto* v = new std::vector<int>(100);
  delete v;
  EXPECT_GE(g_allocations.load() - before, 2);
#ifdef PACE_COUNT_MALLOC
  const long mallocs = g_mallocs.load();
  Eigen::ArrayXf a(1000);
  a.setZero();
  EXPECT_GE(g_mallocs.load() - mallocs, 1) << "Eigen's allocation was not seen";
#endif
}

TEST(AllocationTest, PlanDoesNotAllocateOneThread) { ExpectNoAllocationAcrossIterations(1); }
TEST(AllocationTest, PlanDoesNotAllocateTwoThreads) { ExpectNoAllocationAcrossIterations(2); }
// The car models add the step-average, yaw-rate and braking passes: they must not allocate either.
TEST(AllocationTest, PlanDoesNotAllocateForTheCars) {
  ExpectNoAllocationAcrossIterations(1, "f1tenth");
  ExpectNoAllocationAcrossIterations(2, "paper-car");
}

}  // namespace
}  // namespace pace::planner
