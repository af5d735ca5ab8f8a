// pace-load: a bounded gRPC load generator for pace-server's Forecaster.
//
//   pace-load --target 127.0.0.1:50051 --callers 16 --rate 0 --seconds 10
//   pace-load --target ... --callers 1 --seconds 10 --baseline-model models/weights/compact
//   pace-load --target ... --robots 8 --robot-rate 5 --seconds 20      (Fleet mode: fleet_load.h)
//   pace-load --target B --send-through A --robots 64 --notes 200 --stops 20
//                                                   (Fleet delivery mode: delivery_load.h)
//
// N callers, each on its own connection (like N robots), send Forecast requests for T seconds: at R
// requests/s in total (spread evenly over the callers), or back to back with --rate 0. Prints throughput,
// latency percentiles, errors by status and the mean batch size the server reported in its answers.
// With --baseline-model, the same inputs first run through the runtime in this process at batch 1, so the
// gRPC overhead is measured against a baseline from the same run.
// Every loop is bounded by --seconds; only loopback or the given target is contacted.
#include <grpcpp/grpcpp.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <map>
#include <mutex>
#include <random>
#include <thread>

#include "delivery_load.h"
#include "fleet_load.h"
#include "load_common.h"
#include "pace/core/version.h"
#include "pace/models/runtime.h"
#include "pace/proto/convert.h"
#include "pace/v1/forecaster.grpc.pb.h"

namespace {

using Clock = std::chrono::steady_clock;

using pace::load::Percentile;
using pace::load::SyntheticLevel1;

pace::v1::ForecastRequest MakeRequest(int seed) {
  pace::v1::ForecastRequest req;
  pace::proto::GridToProto(SyntheticLevel1(seed), req.mutable_level1());
  pace::v1::Instruction* in = req.add_instructions();
  in->set_direction(seed % 2 ? pace::v1::DIRECTION_LEFT : pace::v1::DIRECTION_RIGHT);
  in->set_severity(1 + seed % 6);
  in->set_distance(pace::v1::DISTANCE_BIN_MEDIUM);
  return req;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"pace-load: bounded load generator for pace-server"};
  app.set_version_flag("--version", pace::kVersionString);
  std::string target = "127.0.0.1:50051";
  int callers = 1;
  double rate = 0.0;
  double seconds = 10.0;
  double deadline_ms = 1000.0;
  std::string baseline_model;
  int baseline_runs = 50;
  std::string label;
  app.add_option("--target", target, "pace-server HOST:PORT")->capture_default_str();
  app.add_option("--callers", callers, "concurrent callers, each on its own connection")
      ->check(CLI::Range(1, 1024));
  app.add_option("--rate", rate, "total requests per second; 0 = each caller back to back")
      ->check(CLI::Range(0.0, 1e6));
  app.add_option("--seconds", seconds, "duration")->check(CLI::Range(0.1, 3600.0));
  app.add_option("--deadline-ms", deadline_ms, "per-call deadline")->capture_default_str();
  app.add_option("--baseline-model", baseline_model,
                 "model dir: also time the runtime in-process at batch 1");
  app.add_option("--baseline-runs", baseline_runs, "in-process runs for the baseline")->capture_default_str();
  app.add_option("--label", label, "a name for this run's row");
  pace::load::FleetLoadOptions fleet;
  app.add_option("--robots", fleet.robots,
                 "Fleet mode: this many robots, each streaming observations over Fleet.Connect")
      ->check(CLI::Range(1, 1024));
  app.add_option("--robot-rate", fleet.rate_hz, "Fleet mode: observations per second per robot")
      ->check(CLI::Range(0.1, 1000.0))
      ->capture_default_str();
  app.add_option("--auth-file", fleet.auth_file, "Fleet mode: the server's auth JSON (robot ids and tokens)");
  pace::load::DeliveryLoadOptions delivery;
  app.add_option("--send-through", delivery.send_through,
                 "Fleet delivery mode (with --robots): the supervisor sends notes and stops through this "
                 "HOST:PORT (another replica, or --target itself) and their delivery latency is measured");
  app.add_option("--notes", delivery.notes, "Fleet delivery mode: notes sent, one at a time")
      ->check(CLI::Range(0, 100000))
      ->capture_default_str();
  app.add_option("--stops", delivery.stops, "Fleet delivery mode: emergency stops of every robot")
      ->check(CLI::Range(0, 10000))
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  if (!delivery.send_through.empty()) {
    delivery.target = target;
    delivery.robots = fleet.robots;
    delivery.label = label;
    return pace::load::RunDeliveryLoad(delivery);
  }
  if (app.count("--robots") > 0) {
    fleet.target = target;
    fleet.seconds = seconds;
    fleet.label = label;
    return pace::load::RunFleetLoad(fleet);
  }

  double baseline_median = 0.0;
  if (!baseline_model.empty()) {
    pace::models::RuntimeOptions o;
    o.model_dir = baseline_model;
    auto rt = pace::models::ForecasterRuntime::Load(o);
    if (!rt.ok()) {
      std::fprintf(stderr, "pace-load: baseline: %s\n", rt.status().ToString().c_str());
      return 2;
    }
    std::vector<double> t;
    for (int i = 0; i < baseline_runs; ++i) {
      auto req = MakeRequest(i);
      pace::models::ForecastInput in;
      in.level1 = *pace::proto::GridFromProto(req.level1());
      in.instructions = *pace::proto::InstructionsFromProto(req.instructions());
      const auto start = Clock::now();
      auto out = (*rt)->Run({in});
      t.push_back(std::chrono::duration<double, std::milli>(Clock::now() - start).count());
      if (!out.ok()) return 2;
    }
    baseline_median = Percentile(t, 50);
    std::printf("in-process runtime, batch 1 (%s): median %.2f ms over %d runs\n",
                (*rt)->info().precision.c_str(), baseline_median, baseline_runs);
  }

  std::mutex mu;
  std::vector<double> latencies;
  std::map<std::string, long long> errors;
  long long batch_sum = 0, ok_count = 0;
  const auto start = Clock::now();
  const auto stop =
      start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
  std::vector<std::thread> threads;
  for (int c = 0; c < callers; ++c) {
    threads.emplace_back([&, c] {
      grpc::ChannelArguments args;
      args.SetInt("pace.load.caller", c);  // a distinct argument gives each caller its own connection
      auto channel = grpc::CreateCustomChannel(target, grpc::InsecureChannelCredentials(), args);
      auto stub = pace::v1::Forecaster::NewStub(channel);
      const pace::v1::ForecastRequest req = MakeRequest(c);
      const double period_s = rate > 0 ? callers / rate : 0.0;
      auto next = start + std::chrono::duration_cast<Clock::duration>(
                              std::chrono::duration<double>(period_s * c / callers));
      std::vector<double> mine;
      std::map<std::string, long long> my_errors;
      long long my_batch = 0, my_ok = 0;
      while (true) {
        if (period_s > 0) std::this_thread::sleep_until(next);
        if (Clock::now() >= stop) break;
        grpc::ClientContext ctx;
        ctx.set_deadline(std::chrono::system_clock::now() +
                         std::chrono::microseconds(static_cast<long long>(deadline_ms * 1000)));
        pace::v1::ForecastResponse resp;
        const auto t0 = Clock::now();
        grpc::Status s = stub->Forecast(&ctx, req, &resp);
        const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
        if (s.ok()) {
          mine.push_back(ms);
          my_batch += resp.batch_size();
          ++my_ok;
        } else {
          ++my_errors[pace::StatusCodeName(static_cast<pace::StatusCode>(s.error_code()))];
        }
        if (period_s > 0)
          next += std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(period_s));
      }
      std::lock_guard<std::mutex> lock(mu);
      latencies.insert(latencies.end(), mine.begin(), mine.end());
      for (auto& [k, v] : my_errors) errors[k] += v;
      batch_sum += my_batch;
      ok_count += my_ok;
    });
  }
  for (auto& t : threads) t.join();
  const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
  long long error_count = 0;
  std::string error_text;
  for (auto& [k, v] : errors) {
    error_count += v;
    error_text += (error_text.empty() ? "" : ", ") + k + " " + std::to_string(v);
  }
  if (error_text.empty()) error_text = "none";
  const double p50 = Percentile(latencies, 50);
  std::printf("\n| run | callers | rate (req/s) | ok/s | p50 ms | p95 ms | p99 ms | errors | mean batch |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|\n");
  std::printf("| %s | %d | %s | %.1f | %.2f | %.2f | %.2f | %s | %.2f |\n",
              label.empty() ? "-" : label.c_str(), callers,
              rate > 0 ? std::to_string(static_cast<int>(rate)).c_str() : "max", ok_count / elapsed, p50,
              Percentile(latencies, 95), Percentile(latencies, 99), error_text.c_str(),
              ok_count ? static_cast<double>(batch_sum) / ok_count : 0.0);
  if (baseline_median > 0 && !latencies.empty()) {
    std::printf("\ngRPC overhead at this load: p50 %.2f ms vs in-process %.2f ms = %+.1f%%\n", p50,
                baseline_median, 100.0 * (p50 - baseline_median) / baseline_median);
  }
  return error_count > 0 && ok_count == 0 ? 1 : 0;
}
