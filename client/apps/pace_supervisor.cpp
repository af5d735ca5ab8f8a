// pace-supervisor: the remote supervisor of a fleet. Subcommands:
//   list                              every robot with its telemetry
//   send --robot ID... | --all --text "sharp right in 5 m" [--id ID] [--ttl S]
//   watch [--robot ID...] [--count N] [--duration S]    fleet events
//   estop --engage | --clear  --robot ID... | --all  [--reason TEXT]
// A pure client of the Fleet service: it links neither the simulator nor the models. The co-driver that
// knows the simulated worlds is pace-oracle. See client/README.md.
#include <grpcpp/grpcpp.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "fleet_options.h"
#include "pace/client/fleet_channel.h"
#include "pace/core/instruction.h"
#include "pace/proto/convert.h"
#include "pace/v1/fleet.grpc.pb.h"

namespace {

using pace::client::FleetChannel;

int Fail(const grpc::Status& s) { return pace::client::apps::FailRpc("pace-supervisor", s); }

int List(const FleetChannel& fleet) {
  grpc::ClientContext ctx;
  fleet.Authorize(&ctx);
  pace::v1::ListRobotsResponse resp;
  grpc::Status s = fleet.stub().ListRobots(&ctx, {}, &resp);
  if (!s.ok()) return Fail(s);
  std::cout << std::left << std::setw(14) << "robot" << std::setw(11) << "connected" << std::setw(26)
            << "pose" << std::setw(12) << "fc age ms" << std::setw(12) << "latency ms" << std::setw(7)
            << "estop"
            << "instructions\n";
  for (const auto& r : resp.robots()) {
    std::ostringstream pose, ins;
    pose << std::fixed << std::setprecision(2) << r.pose().x() << "," << r.pose().y() << ","
         << r.pose().theta();
    for (const auto& a : r.instructions()) {
      auto in = pace::proto::InstructionFromProto(a.instruction(), false);
      ins << a.instruction_id() << ":" << (in.ok() ? pace::ToString(*in) : "?") << " ["
          << pace::v1::DeliveryState_Name(a.state()) << "] ";
    }
    std::cout << std::setw(14) << r.robot_id() << std::setw(11) << (r.connected() ? "yes" : "no")
              << std::setw(26) << pose.str() << std::setw(12) << std::lround(r.forecast_age_ms())
              << std::setw(12) << std::lround(r.forecast_latency_ms()) << std::setw(7)
              << (r.emergency_stopped() ? "ON" : "-") << ins.str() << "\n";
  }
  return 0;
}

int Send(const FleetChannel& fleet, const std::vector<std::string>& robots, bool all, const std::string& text,
         const std::string& id, double ttl) {
  grpc::ClientContext ctx;
  fleet.Authorize(&ctx);
  pace::v1::SendInstructionRequest req;
  for (const auto& r : robots) req.add_robot_ids(r);
  req.set_all_robots(all);
  req.set_text(text);
  req.set_instruction_id(id);
  req.set_ttl_s(ttl);
  pace::v1::SendInstructionResponse resp;
  grpc::Status s = fleet.stub().SendInstruction(&ctx, req, &resp);
  if (!s.ok()) return Fail(s);
  std::cout << "instruction " << resp.instruction_id() << ":";
  for (const auto& p : resp.parsed()) {
    auto in = pace::proto::InstructionFromProto(p, false);
    std::cout << " [" << (in.ok() ? pace::ToString(*in) : "?") << "]";
  }
  std::cout << "\n";
  for (const auto& r : resp.results()) {
    std::cout << "  " << r.robot_id() << ": " << pace::v1::DeliveryState_Name(r.state())
              << (r.message().empty() ? "" : " (" + r.message() + ")") << "\n";
  }
  return 0;
}

int Watch(const FleetChannel& fleet, const std::vector<std::string>& robots, int count, double duration) {
  grpc::ClientContext ctx;
  fleet.Authorize(&ctx);
  if (duration > 0) {
    ctx.set_deadline(std::chrono::system_clock::now() +
                     std::chrono::milliseconds(static_cast<int64_t>(duration * 1000)));
  }
  pace::v1::WatchFleetRequest req;
  for (const auto& r : robots) req.add_robot_ids(r);
  auto reader = fleet.stub().WatchFleet(&ctx, req);
  pace::v1::FleetEvent e;
  int n = 0;
  while ((count <= 0 || n < count) && reader->Read(&e)) {
    std::cout << pace::v1::FleetEventType_Name(e.type()) << " robot=" << e.robot_id()
              << (e.instruction_id().empty() ? "" : " instruction=" + e.instruction_id()) << " "
              << e.message() << std::endl;
    ++n;
  }
  ctx.TryCancel();
  grpc::Status s = reader->Finish();
  if (!s.ok() && s.error_code() != grpc::StatusCode::DEADLINE_EXCEEDED &&
      s.error_code() != grpc::StatusCode::CANCELLED) {
    return Fail(s);
  }
  return 0;
}

int Estop(const FleetChannel& fleet, const std::vector<std::string>& robots, bool all, bool engage,
          const std::string& reason) {
  grpc::ClientContext ctx;
  fleet.Authorize(&ctx);
  pace::v1::EmergencyStopRequest req;
  req.set_engage(engage);
  for (const auto& r : robots) req.add_robot_ids(r);
  req.set_all_robots(all);
  req.set_reason(reason);
  pace::v1::EmergencyStopResponse resp;
  grpc::Status s = fleet.stub().EmergencyStop(&ctx, req, &resp);
  if (!s.ok()) return Fail(s);
  std::cout << "emergency stop " << (engage ? "engaged" : "cleared") << " for";
  for (const auto& r : resp.robot_ids()) std::cout << " " << r;
  std::cout << "\n";
  // Robots another replica holds did not get the stop from this one.
  int rc = 0;
  for (const auto& [robot, replica] : resp.held_elsewhere()) {
    std::cout << robot << ": relayed through replica " << replica << "\n";
  }
  if (!resp.relay_error().empty()) {
    std::cerr << "pace-supervisor: warning: the stop may not have reached the robots of other replicas: "
              << resp.relay_error() << "\n";
    rc = 3;
  }
  // The robots have the stop; the server could not store it, so a restart would forget it.
  if (!resp.store_error().empty()) {
    std::cerr << "pace-supervisor: warning: the stop reached the robots but was not recorded: "
              << resp.store_error() << "\n";
    return 3;
  }
  return rc;
}

}  // namespace

int main(int argc, char** argv) {
  pace::client::FleetConnection connection;
  CLI::App app{"pace-supervisor: list, instruct, watch and stop a fleet of robots"};
  pace::client::apps::AddFleetConnectionOptions(app, &connection);
  app.require_subcommand(1);
  std::vector<std::string> robots;
  bool all = false, engage = false, clear = false;
  std::string text, id, reason;
  double ttl = 60.0, duration = 0.0;
  int count = 0;
  auto* list = app.add_subcommand("list", "every robot with its telemetry");
  auto* send = app.add_subcommand("send", "send a natural-language instruction");
  send->add_option("--robot", robots, "robot id (repeat)");
  send->add_flag("--all", all, "every robot");
  send->add_option("--text", text, "e.g. \"sharp right in 5 m\"")->required();
  send->add_option("--id", id, "instruction id (idempotent); empty = server assigns");
  send->add_option("--ttl", ttl, "time-to-live, s")->capture_default_str();
  auto* watch = app.add_subcommand("watch", "stream fleet events");
  watch->add_option("--robot", robots, "robot id (repeat); none = all");
  watch->add_option("--count", count, "stop after this many events (0 = never)");
  watch->add_option("--duration", duration, "stop after this many seconds (0 = never)");
  auto* estop = app.add_subcommand("estop", "engage or clear the emergency stop");
  estop->add_option("--robot", robots, "robot id (repeat)");
  estop->add_flag("--all", all, "every robot");
  estop->add_flag("--engage", engage, "engage (latched)");
  estop->add_flag("--clear", clear, "clear");
  estop->add_option("--reason", reason, "why");
  CLI11_PARSE(app, argc, argv);
  pace::StatusOr<FleetChannel> fleet = FleetChannel::Open(connection);
  if (!fleet.ok()) {
    std::cerr << "pace-supervisor: " << fleet.status().message() << "\n";
    return 2;
  }
  if (*list) return List(*fleet);
  if (*send) return Send(*fleet, robots, all, text, id, ttl);
  if (*watch) return Watch(*fleet, robots, count, duration);
  if (*estop) {
    if (engage == clear) {
      std::cerr << "pace-supervisor: estop needs exactly one of --engage, --clear\n";
      return 2;
    }
    return Estop(*fleet, robots, all, engage, reason);
  }
  return 2;
}
