// pace/models/runtime.h — runs the exported forecaster (TorchScript) from C++.
//
// Loads a model directory written by `python3 -m pace_models.export` (model.json + forecaster.ts, and
// forecaster_bf16.ts for the bf16 path), validates requests, and runs a whole batch in one forward pass.
//
//   pace::models::RuntimeOptions options;
//   options.model_dir = "models/weights/compact";
//   auto runtime = pace::models::ForecasterRuntime::Load(options);
//   if (!runtime.ok()) return runtime.status();
//   pace::models::ForecastInput in{level1, instructions};
//   pace::StatusOr<std::vector<pace::Forecast>> out = (*runtime)->Run({in});
//
// Threading: Load() once; Run() may be called from any thread. Calls are serialised internally unless
// RuntimeOptions::concurrent_runs is set. libtorch's intra-op thread count is a process-wide setting: the
// last Load() sets it.
#pragma once

#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "pace/core/forecast.h"
#include "pace/core/grid.h"
#include "pace/core/instruction.h"
#include "pace/core/status.h"
#include "pace/models/input.h"

namespace pace::models {

enum class Precision { kAuto, kFloat32, kBFloat16 };

struct RuntimeOptions {
  std::string model_dir = "models/weights/compact";  // directory with model.json and forecaster*.ts
  int intra_op_threads = 2;                          // libtorch intra-op threads (process-wide)
  Precision precision = Precision::kAuto;  // kAuto: bf16 when the CPU has AVX-512 BF16 or AMX, else fp32
  bool with_confidence = true;             // fill Forecast::cell_confidence
  int warmup_batches = 1;                  // forward passes at load time, so the first request is not slow
  // Largest batch one forward pass takes; a larger Run() batch runs as consecutive chunks of this size.
  // On a 2-core CPU the per-sample cost falls up to batch 4 and rises after (the full-resolution
  // activations of larger batches leave the cache; bench/results/models-bench/README.md), so 4 is the
  // default. 0: no limit.
  int max_forward_batch = 4;
  // false: Run() calls are serialised (one forward pass at a time, using intra_op_threads). true: each
  // calling thread runs its own pass concurrently (TorchScript inference is re-entrant); meant for
  // intra_op_threads = 1 with one caller per core, as the server's batcher workers do.
  bool concurrent_runs = false;
  // Process-wide glibc malloc settings for inference (see ConfigureAllocatorForInference).
  bool configure_allocator = true;

  Status Validate() const;
};

// Keeps the forward pass's large activation buffers in the heap between passes: glibc's mmap threshold
// fixed at 32 MB (its maximum) and the trim threshold at 256 MB. With glibc's defaults the threshold
// adapts to the allocation history, and in some processes every pass mmaps and page-faults its
// multi-megabyte tensors afresh: pace_models_bench measured the bf16 serving graph 1.9-2.6x slower that
// way (models/README.md, "Serving graph"). The price is that freed activations stay mapped (bounded by
// the peak of one pass per worker). Returns false where the C library refused or is not glibc.
bool ConfigureAllocatorForInference();

struct ModelInfo {
  std::string name;           // e.g. "compact"
  std::string version;        // e.g. "1"
  std::string model_version;  // "name/version", stamped on every forecast
  std::string precision;      // "fp32" or "bf16": what Run() uses
  long long parameters = 0;
  std::string metadata_json;  // model.json as written by the export
};

class ForecasterRuntime {
 public:
  static StatusOr<std::unique_ptr<ForecasterRuntime>> Load(const RuntimeOptions& options);
  ~ForecasterRuntime();
  ForecasterRuntime(const ForecasterRuntime&) = delete;
  ForecasterRuntime& operator=(const ForecasterRuntime&) = delete;

  // One forward pass for the whole batch (1..kMaxBatch inputs). Fails as a whole if any input is invalid,
  // naming its index; callers that batch for many clients validate each request first
  // (ValidateForecastInput, input.h).
  StatusOr<std::vector<Forecast>> Run(const std::vector<ForecastInput>& batch) const;

  const ModelInfo& info() const { return info_; }

  static constexpr int kMaxBatch = 256;

 private:
  struct Impl;
  explicit ForecasterRuntime(std::unique_ptr<Impl> impl, ModelInfo info);
  std::unique_ptr<Impl> impl_;
  ModelInfo info_;
  mutable std::mutex mu_;
};

// Sub-cell peak of a row-major heatmap (height x width): the peak cell refined by a parabola through it and
// its two neighbours along each axis, returned in the robot frame (metres) with the peak value.
// Mirrors pace_models.dataset.heatmap_peak_m.
struct HeatmapPeak {
  Eigen::Vector2d point_m{0.0, 0.0};
  float value = 0.0f;
};
HeatmapPeak FindHeatmapPeak(const float* heatmap, int width, int height, float resolution_m);

// Whether this CPU has bf16 matrix support (AVX-512 BF16 or AMX), read from /proc/cpuinfo.
bool CpuHasBf16();

}  // namespace pace::models
