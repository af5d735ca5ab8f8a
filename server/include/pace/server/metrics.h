// pace/server/metrics.h — the server's counters and histograms, rendered in Prometheus text format.
//
//   metrics.CountRequest("Forecast", StatusCode::kOk);
//   metrics.ObserveBatch(4, /*compute_ms=*/12.5);
//   std::string page = metrics.RenderPrometheus();   // served on GET /metrics
//
// Threading: every method may be called from any thread (one mutex; nothing here is on a per-cell or
// per-rollout path, only per request and per batch).
#pragma once

#include <map>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "pace/core/status.h"

namespace pace::server {

class Histogram {
 public:
  explicit Histogram(std::vector<double> upper_bounds);
  void Observe(double v);
  // Appends the Prometheus lines for metric `name` (with optional extra labels, e.g. `method="Forecast"`).
  void Render(const std::string& name, const std::string& help, std::string* out) const;
  double sum() const { return sum_; }
  long long count() const { return count_; }

 private:
  std::vector<double> bounds_;
  std::vector<long long> counts_;  // per bucket (not cumulative)
  double sum_ = 0.0;
  long long count_ = 0;
};

class Metrics {
 public:
  Metrics();
  void CountRequest(const std::string& method, StatusCode code);
  void ObserveBatch(int batch_size, double compute_ms);
  void ObserveQueueMs(double ms);
  void SetQueueDepth(int depth);
  void SetModelInfo(const std::string& model_version, const std::string& precision, bool ready);
  void CountRejected(const std::string& reason);  // overloaded, expired, cancelled

  std::string RenderPrometheus() const;

  // For pace-load and tests: mean batch size over all batches so far, and the request count per status.
  double MeanBatchSize() const;
  long long RequestCount(const std::string& method, StatusCode code) const;

 private:
  mutable std::mutex mu_;
  std::map<std::pair<std::string, std::string>, long long> requests_;  // (method, code name)
  std::map<std::string, long long> rejected_;
  Histogram batch_size_;
  Histogram queue_ms_;
  Histogram compute_ms_;
  int queue_depth_ = 0;
  std::string model_version_;
  std::string precision_;
  bool ready_ = false;
};

}  // namespace pace::server
