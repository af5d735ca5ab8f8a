#include "pace/models/runtime.h"

#include <ATen/Parallel.h>
#include <torch/script.h>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "pace/core/config.h"
#include "pace/core/file.h"
#include "pace/models/encoding.h"

namespace pace::models {

struct ForecasterRuntime::Impl {
  torch::jit::Module module;
  bool with_confidence = true;
  int max_forward_batch = 0;
  bool concurrent_runs = false;
};

Status RuntimeOptions::Validate() const {
  if (model_dir.empty()) return InvalidArgumentError("model_dir is empty");
  PACE_RETURN_IF_ERROR(CheckCount("intra_op_threads", intra_op_threads, 1, 256));
  PACE_RETURN_IF_ERROR(CheckCount("warmup_batches", warmup_batches, 0, 100));
  PACE_RETURN_IF_ERROR(CheckCount("max_forward_batch", max_forward_batch, 0, ForecasterRuntime::kMaxBatch));
  return Status::Ok();
}

bool ConfigureAllocatorForInference() {
#if defined(__GLIBC__)
  const bool mmap_ok = mallopt(M_MMAP_THRESHOLD, 32 * 1024 * 1024) == 1;
  const bool trim_ok = mallopt(M_TRIM_THRESHOLD, 256 * 1024 * 1024) == 1;
  return mmap_ok && trim_ok;
#else
  return false;
#endif
}

bool CpuHasBf16() {
  std::ifstream f("/proc/cpuinfo");
  std::string line;
  while (std::getline(f, line)) {
    if (line.rfind("flags", 0) == 0) {
      return line.find(" avx512_bf16") != std::string::npos || line.find(" amx_bf16") != std::string::npos;
    }
  }
  return false;
}

HeatmapPeak FindHeatmapPeak(const float* h, int width, int height, float resolution_m) {
  int best = 0;
  const int n = width * height;
  for (int i = 1; i < n; ++i) {
    if (h[i] > h[best]) best = i;
  }
  const int r = best / width, c = best % width;
  // Vertex of the parabola through (-1, a), (0, b), (1, c): (a - c) / (2 (a - 2b + c)).
  const auto refine = [](double a, double b, double cc) {
    const double d = a - 2.0 * b + cc;
    if (d >= 0.0) return 0.0;
    return std::clamp((a - cc) / (2.0 * d), -0.5, 0.5);
  };
  const double dr = (r > 0 && r < height - 1) ? refine(h[best - width], h[best], h[best + width]) : 0.0;
  const double dc = (c > 0 && c < width - 1) ? refine(h[best - 1], h[best], h[best + 1]) : 0.0;
  HeatmapPeak p;
  p.point_m = {(c + dc + 0.5 - width * 0.5) * resolution_m, (r + dr + 0.5 - height * 0.5) * resolution_m};
  p.value = h[best];
  return p;
}

ForecasterRuntime::ForecasterRuntime(std::unique_ptr<Impl> impl, ModelInfo info)
    : impl_(std::move(impl)), info_(std::move(info)) {}
ForecasterRuntime::~ForecasterRuntime() = default;

StatusOr<std::unique_ptr<ForecasterRuntime>> ForecasterRuntime::Load(const RuntimeOptions& options) {
  PACE_RETURN_IF_ERROR(options.Validate());
  namespace fs = std::filesystem;
  const fs::path dir(options.model_dir);
  const fs::path meta_path = dir / "model.json";
  PACE_ASSIGN_OR_RETURN(const std::string meta_text, ReadFileText("model description", meta_path.string()));
  nlohmann::json meta = nlohmann::json::parse(meta_text, nullptr, /*allow_exceptions=*/false);
  if (meta.is_discarded() || !meta.is_object()) {
    return DataLossError("model: " + meta_path.string() + " is not valid JSON");
  }
  // Read by type: json::value() throws when a key holds another type, and model.json is outside input.
  const auto text_of = [&](const char* key, const std::string& otherwise) {
    return meta.contains(key) && meta[key].is_string() ? meta[key].get<std::string>() : otherwise;
  };
  const auto int_of = [](const nlohmann::json& j, const char* key, long long otherwise) {
    return j.contains(key) && j[key].is_number_integer() ? j[key].get<long long>() : otherwise;
  };
  ModelInfo info;
  info.name = text_of("name", "");
  info.version = text_of("version", "");
  info.model_version = text_of("model_version", info.name + "/" + info.version);
  info.parameters = int_of(meta, "parameters", 0);
  info.metadata_json = meta_text;
  if (info.name.empty() || info.version.empty()) {
    return DataLossError("model: " + meta_path.string() + " lacks name or version");
  }
  const auto& enc = meta.contains("encoding") ? meta["encoding"] : nlohmann::json();
  if (!enc.is_object() || int_of(enc, "size", -1) != kEncodingSize || int_of(enc, "slots", -1) != kSlots) {
    return FailedPreconditionError(
        "model: " + meta_path.string() + " expects an instruction encoding of size " +
        (enc.is_object() ? std::to_string(int_of(enc, "size", -1)) : std::string("?")) +
        "; this runtime encodes " + std::to_string(kEncodingSize));
  }

  const bool bf16 =
      options.precision == Precision::kBFloat16 ||
      (options.precision == Precision::kAuto && CpuHasBf16() && fs::exists(dir / "forecaster_bf16.ts"));
  const fs::path ts = dir / (bf16 ? "forecaster_bf16.ts" : "forecaster.ts");
  info.precision = bf16 ? "bf16" : "fp32";

  if (options.configure_allocator) ConfigureAllocatorForInference();
  auto impl = std::make_unique<Impl>();
  impl->with_confidence = options.with_confidence;
  impl->max_forward_batch = options.max_forward_batch;
  impl->concurrent_runs = options.concurrent_runs;
  at::set_num_threads(options.intra_op_threads);
  try {
    impl->module = torch::jit::load(ts.string());
    impl->module.eval();
  } catch (const std::exception& e) {
    return DataLossError("model: cannot load " + ts.string() + ": " + e.what());
  }
  std::unique_ptr<ForecasterRuntime> rt(new ForecasterRuntime(std::move(impl), std::move(info)));
  if (options.warmup_batches > 0) {
    ForecastInput blank{
        OccupancyGrid::Filled(kStandardGridSize, kStandardGridSize, kStandardResolutionM, kUnknown), {}};
    for (int i = 0; i < options.warmup_batches; ++i) {
      StatusOr<std::vector<Forecast>> out = rt->Run({blank});
      if (!out.ok()) return out.status().WithPrefix("model warm-up");
    }
  }
  return rt;
}

StatusOr<std::vector<Forecast>> ForecasterRuntime::Run(const std::vector<ForecastInput>& batch) const {
  const int64_t b = static_cast<int64_t>(batch.size());
  if (b < 1 || b > kMaxBatch) {
    return InvalidArgumentError("batch of " + std::to_string(b) + " inputs; expected 1.." +
                                std::to_string(kMaxBatch));
  }
  for (int64_t i = 0; i < b; ++i) {
    PACE_RETURN_IF_ERROR(ValidateForecastInput(batch[i]).WithPrefix("input " + std::to_string(i)));
  }
  constexpr int64_t kSide = kStandardGridSize;
  constexpr int64_t kCells = kSide * kSide;
  torch::Tensor level1 = torch::empty({b, kSide, kSide}, torch::kInt8);
  torch::Tensor enc = torch::empty({b, kEncodingSize}, torch::kFloat32);
  for (int64_t i = 0; i < b; ++i) {
    std::memcpy(level1.data_ptr<int8_t>() + i * kCells, batch[i].level1.cells().data(), kCells);
    const Encoding e = EncodeInstructions(batch[i].instructions);
    std::memcpy(enc.data_ptr<float>() + i * kEncodingSize, e.data(), sizeof(float) * kEncodingSize);
  }

  torch::Tensor classes, confidence, heatmap;
  const auto start = std::chrono::steady_clock::now();
  {
    std::unique_lock<std::mutex> lock(mu_, std::defer_lock);
    if (!impl_->concurrent_runs) lock.lock();
    try {
      c10::InferenceMode guard;
      // Chunks of at most max_forward_batch, concatenated: the same outputs as one pass (the network has
      // no batch-coupled layers), at the per-sample cost of the best batch size.
      const int64_t chunk = impl_->max_forward_batch > 0 ? impl_->max_forward_batch : b;
      std::vector<torch::Tensor> cls, conf, heat;
      for (int64_t lo = 0; lo < b; lo += chunk) {
        const int64_t n = std::min(chunk, b - lo);
        auto out = impl_->module.forward({level1.narrow(0, lo, n), enc.narrow(0, lo, n)}).toTuple();
        cls.push_back(out->elements()[0].toTensor());
        conf.push_back(out->elements()[1].toTensor().to(torch::kFloat32));
        heat.push_back(out->elements()[2].toTensor().to(torch::kFloat32));
      }
      classes = (cls.size() == 1 ? cls[0] : torch::cat(cls)).contiguous();
      confidence = (conf.size() == 1 ? conf[0] : torch::cat(conf)).contiguous();
      heatmap = (heat.size() == 1 ? heat[0] : torch::cat(heat)).contiguous();
    } catch (const std::exception& e) {
      return InternalError(std::string("model forward pass failed: ") + e.what());
    }
  }
  const double compute_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  if (classes.scalar_type() != torch::kInt8 || classes.numel() != b * kCells ||
      heatmap.numel() != b * kCells) {
    return InternalError("model returned tensors of unexpected type or shape");
  }

  std::vector<Forecast> result(static_cast<size_t>(b));
  for (int64_t i = 0; i < b; ++i) {
    Forecast& f = result[i];
    std::vector<int8_t> cells(classes.data_ptr<int8_t>() + i * kCells,
                              classes.data_ptr<int8_t>() + (i + 1) * kCells);
    f.level2 = OccupancyGrid::Filled(kSide, kSide, kStandardResolutionM, kUnknown);
    f.level2.mutable_cells() = std::move(cells);
    if (impl_->with_confidence) {
      const float* c = confidence.data_ptr<float>() + i * kCells;
      f.cell_confidence.assign(c, c + kCells);
    }
    const HeatmapPeak peak =
        FindHeatmapPeak(heatmap.data_ptr<float>() + i * kCells, kSide, kSide, kStandardResolutionM);
    f.subgoal = peak.point_m;
    f.subgoal_confidence = peak.value;
    f.model_version = info_.model_version;
    f.compute_ms = compute_ms;
    f.batch_size = static_cast<uint32_t>(b);
  }
  return result;
}

}  // namespace pace::models
