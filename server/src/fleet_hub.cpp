#include "pace/server/fleet_hub.h"

#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <set>

#include "pace/core/clock.h"
#include "pace/core/text.h"

namespace pace::server {
namespace {

void Call(LinkCall& c) {
  switch (c.kind) {
    case LinkCall::Kind::kWelcome:
      c.link->SendWelcome();
      return;
    case LinkCall::Kind::kInstructions:
      c.link->SendInstructions(c.instructions, std::move(c.note_ids));
      return;
    case LinkCall::Kind::kEmergencyStop:
      c.link->SendEmergencyStop(c.estop);
      return;
    case LinkCall::Kind::kClose:
      c.link->Close(c.close.code(), c.close.message());
      return;
  }
}

}  // namespace

FleetHub::FleetHub(const FleetHubOptions& options, const std::vector<std::string>& configured,
                   std::unique_ptr<FleetStore> store, FleetEventSink* events)
    : options_(options), core_(options.core, configured), store_(std::move(store)), events_(events) {
  writer_ = std::thread([this] { WriterLoop(); });
}

StatusOr<std::unique_ptr<FleetHub>> FleetHub::Create(const FleetHubOptions& options,
                                                     const std::vector<std::string>& configured,
                                                     std::unique_ptr<FleetStore> store,
                                                     FleetEventSink* events) {
  if (store == nullptr) return InvalidArgumentError("fleet hub: no store");
  // Replicas sharing a store keep only the notes of the robots they hold (adopted when a robot attaches).
  std::vector<TrackedNote> notes;
  if (options.replica_id.empty() || !store->shared()) {
    PACE_ASSIGN_OR_RETURN(notes, store->LoadActiveNotes());
  }
  PACE_ASSIGN_OR_RETURN(auto stops, store->LoadEstops());
  std::unique_ptr<FleetHub> hub(new FleetHub(options, configured, std::move(store), events));
  const size_t resumed = hub->core_.Restore(std::move(notes), stops);
  if (resumed > 0) spdlog::info("fleet: resumed {} pending instruction(s) from the store", resumed);
  return hub;
}

FleetHub::~FleetHub() {
  StopClock();
  StopWriter();
}

void FleetHub::Run(FleetEffects fx) {
  // Stops and closes first: a stop must not wait for anything.
  for (LinkCall& c : fx.calls) {
    if (c.kind == LinkCall::Kind::kEmergencyStop || c.kind == LinkCall::Kind::kClose) Call(c);
  }
  if (fx.store_before_calls) {
    // A first odometry mark is written before the robot hears more (FleetEffects): the write-behind queue
    // could still hold it when the process dies, and the next holder would age the note from too late.
    // A failed write is logged as any other; the note is still delivered.
    WriteNow(fx.notes, {}, {});
    fx.notes.clear();
  }
  Write(std::move(fx.notes), std::move(fx.estops), std::move(fx.audit));
  if (events_ != nullptr) {
    for (const FleetEvent& e : fx.events) events_->Publish(e);
  }
  if (shared() && !fx.events.empty()) {  // the other replicas' watchers see them too (WriterLoop)
    std::lock_guard<std::mutex> lock(write_mu_);
    if (!stop_writer_) {  // after Shutdown nothing relays them (and Flush must not wait for them)
      for (FleetEvent& e : fx.events) {
        if (pending_events_.size() >= kMaxPendingAudit) pending_events_.pop_front();
        pending_events_.push_back(std::move(e));
      }
      write_cv_.notify_one();
    }
  }
  for (LinkCall& c : fx.calls) {
    if (c.kind != LinkCall::Kind::kEmergencyStop && c.kind != LinkCall::Kind::kClose) Call(c);
  }
  // fx.released goes here, after every call.
}

void FleetHub::Write(std::vector<TrackedNote> notes, std::vector<std::pair<std::string, EstopRecord>> estops,
                     std::vector<AuditEntry> audit) {
  if (notes.empty() && estops.empty() && audit.empty()) return;
  std::unique_lock<std::mutex> lock(write_mu_);
  if (stop_writer_) {  // after Shutdown: write here
    lock.unlock();
    WriteNow(notes, estops, audit);
    return;
  }
  for (TrackedNote& n : notes) {
    // Only the newest revision of a note needs writing (the store would ignore the older ones).
    auto key = std::make_pair(n.instruction_id, n.robot_id);
    auto it = pending_notes_.find(key);
    if (it == pending_notes_.end() || n.revision >= it->second.revision) pending_notes_[key] = std::move(n);
  }
  for (auto& [robot, stop] : estops) {
    auto it = pending_estops_.find(robot);
    if (it == pending_estops_.end() || stop.revision >= it->second.revision) pending_estops_[robot] = stop;
  }
  for (AuditEntry& e : audit) {
    if (pending_audit_.size() >= kMaxPendingAudit) {
      pending_audit_.pop_front();
      if (dropped_audit_++ % 1000 == 0) {
        spdlog::error("fleet: the store is not keeping up; {} audit rows dropped so far", dropped_audit_);
      }
    }
    pending_audit_.push_back(std::move(e));
  }
  write_cv_.notify_one();
}

void FleetHub::WriteNow(const std::vector<TrackedNote>& notes,
                        const std::vector<std::pair<std::string, EstopRecord>>& estops,
                        const std::vector<AuditEntry>& audit) {
  const auto failed = [](const Status& s, const char* what) {
    if (!s.ok()) spdlog::error("fleet: {}: {}", what, s.ToString());
  };
  for (const TrackedNote& n : notes) failed(store_->SaveNote(n), "note write failed");
  for (const auto& [robot, stop] : estops)
    failed(store_->SaveEstop(robot, stop), "emergency stop write failed");
  for (const AuditEntry& e : audit) failed(store_->Audit(e), "audit log write failed");
}

void FleetHub::WriterLoop() {
  std::unique_lock<std::mutex> lock(write_mu_);
  for (;;) {
    write_cv_.wait(lock, [&] { return stop_writer_ || PendingLocked(); });
    if (!PendingLocked()) break;  // stopping, and everything is written
    std::vector<TrackedNote> notes;
    for (auto& [key, n] : pending_notes_) notes.push_back(std::move(n));
    std::vector<std::pair<std::string, EstopRecord>> estops(pending_estops_.begin(), pending_estops_.end());
    std::vector<AuditEntry> audit(std::make_move_iterator(pending_audit_.begin()),
                                  std::make_move_iterator(pending_audit_.end()));
    std::vector<FleetEvent> events(std::make_move_iterator(pending_events_.begin()),
                                   std::make_move_iterator(pending_events_.end()));
    pending_notes_.clear();
    pending_estops_.clear();
    pending_audit_.clear();
    pending_events_.clear();
    writing_ = true;
    lock.unlock();
    WriteNow(notes, estops, audit);
    for (const FleetEvent& e : events) {
      const nlohmann::json j = {{"from", options_.replica_id}, {"type", static_cast<int>(e.type)},
                                {"robot", e.robot_id},         {"instruction", e.instruction_id},
                                {"stamp", e.stamp_unix_ns},    {"message", e.message},
                                {"latency_ms", e.latency_ms}};
      if (Status s = store_->Publish("events", "event\t" + j.dump()); !s.ok()) {
        spdlog::error("fleet: event not relayed to the other replicas: {}", s.ToString());
      }
    }
    lock.lock();
    writing_ = false;
    idle_cv_.notify_all();
  }
  writing_ = false;
  idle_cv_.notify_all();
}

bool FleetHub::PendingLocked() const {
  return !pending_notes_.empty() || !pending_estops_.empty() || !pending_audit_.empty() ||
         !pending_events_.empty();
}

void FleetHub::Flush() {
  std::unique_lock<std::mutex> lock(write_mu_);
  idle_cv_.wait(lock, [&] { return !writing_ && !PendingLocked(); });
}

void FleetHub::StopWriter() {
  {
    std::lock_guard<std::mutex> lock(write_mu_);
    stop_writer_ = true;
  }
  write_cv_.notify_all();
  if (writer_.joinable()) writer_.join();
}

Status FleetHub::CheckTtl(double ttl_s) const {
  if (!(ttl_s > 0.0) || ttl_s > options_.max_instruction_ttl_s) {
    return InvalidArgumentError("ttl_s must be > 0 and at most " +
                                std::to_string(options_.max_instruction_ttl_s) +
                                " (max_instruction_ttl_s); got " + std::to_string(ttl_s));
  }
  return Status::Ok();
}

StatusOr<NoteOutcome> FleetHub::Send(const NoteRequest& req) {
  PACE_RETURN_IF_ERROR(CheckTtl(req.ttl_s));
  if (req.instructions.empty()) return InvalidArgumentError("no instructions");
  if (req.all_robots) LearnPresent();
  const std::vector<std::string> targets = core_.Targets(req.all_robots, req.robot_ids);
  if (targets.empty()) return InvalidArgumentError("no robots addressed (robot_ids or all_robots)");
  const int64_t now = UnixNowNs();
  // A robot another replica holds gets the note through that replica: it is stored here, then announced.
  const std::map<std::string, RobotPresence> elsewhere = HeldElsewhere(targets);
  for (const auto& [robot, p] : elsewhere) core_.Learn(robot);
  NoteOutcome out;
  out.instruction_id = req.instruction_id.empty()
                           ? "i-" + std::to_string(now) + "-" + std::to_string(next_id_.fetch_add(1))
                           : req.instruction_id;
  // Idempotence across restarts: the store knows every id ever used, active or not (read before the lock).
  // A robot whose lookup fails is REJECTED with the store's message, as when the write fails.
  std::map<std::string, NoteState> stored;
  std::map<std::string, Status> unreadable;
  std::vector<std::string> reservable;
  for (const std::string& robot : targets) {
    if (!req.instruction_id.empty()) {
      StatusOr<std::optional<TrackedNote>> old = store_->LoadNote(out.instruction_id, robot);
      if (!old.ok()) {
        unreadable[robot] = old.status();
        continue;
      }
      if (old->has_value()) stored[robot] = (*old)->state;
    }
    reservable.push_back(robot);
  }
  // With replicas, a robot whose stream is not here may have notes only the ledger knows (sent through
  // other replicas): the pending limit counts them. A failed read is REJECTED like a failed lookup.
  std::map<std::string, std::vector<std::string>> ledger_active;
  if (shared()) {
    for (auto it = reservable.begin(); it != reservable.end();) {
      if (core_.HoldsStream(*it)) {
        ++it;
        continue;
      }
      StatusOr<std::vector<TrackedNote>> notes = store_->LoadActiveNotesOf(*it);
      if (!notes.ok()) {
        unreadable[*it] = notes.status();
        it = reservable.erase(it);
        continue;
      }
      std::vector<std::string>& ids = ledger_active[*it];
      for (const TrackedNote& n : *notes) ids.push_back(n.instruction_id);
      ++it;
    }
  }
  FleetEffects fx;
  std::vector<NoteResult> reserved =
      core_.Reserve(out.instruction_id, reservable, req.instructions, now,
                    static_cast<int64_t>(req.ttl_s * 1e9), stored, req.what, &fx, &ledger_active);
  for (const std::string& robot : targets) {  // the results in the order addressed
    auto bad = unreadable.find(robot);
    if (bad == unreadable.end()) {
      out.results.push_back(std::move(reserved.front()));
      reserved.erase(reserved.begin());
      continue;
    }
    spdlog::error("fleet: note {} for {} not accepted: {}", out.instruction_id, robot,
                  bad->second.ToString());
    NoteResult r;
    r.robot_id = robot;
    r.state = NoteState::kRejected;
    r.message = bad->second.message();
    out.results.push_back(std::move(r));
  }
  for (NoteResult& res : out.results) {
    if (!res.reserved) continue;
    // Stored before SendInstruction answers, outside the registry lock.
    const Status saved = store_->SaveNote(*res.reserved);
    res.reserved.reset();
    if (!saved.ok()) {
      res.state = NoteState::kRejected;
      res.message = saved.message();
      spdlog::error("fleet: note {} for {} not stored: {}", out.instruction_id, res.robot_id,
                    saved.ToString());
    }
    fx.Append(core_.Commit(out.instruction_id, res.robot_id, saved, req.what, now));
  }
  Run(std::move(fx));
  if (shared()) {
    // A robot held here keeps its note here. Any other is left to the ledger: the replica holding it
    // (told now) or the next one it connects to adopts it.
    for (NoteResult& res : out.results) {
      if (res.state != NoteState::kAccepted) continue;
      if (!core_.ReleaseIfDetached(res.robot_id)) continue;
      auto e = elsewhere.find(res.robot_id);
      if (e == elsewhere.end()) continue;
      const Status told = store_->Publish("replica:" + e->second.replica, "sync\t" + res.robot_id);
      if (told.ok()) {
        res.message = "delivered through replica \"" + e->second.replica + "\"";
      } else {
        // Stored, so not lost: the robot gets it when it next connects to any replica.
        spdlog::error("fleet: replica {} not told of note {} for {}: {}", e->second.replica,
                      out.instruction_id, res.robot_id, told.ToString());
        res.message = "stored; replica \"" + e->second.replica + "\" could not be told (" + told.message() +
                      "): the robot gets it when it reconnects";
      }
    }
  }
  return out;
}

Status FleetHub::Attach(const std::string& robot_id, std::shared_ptr<RobotLink> link, int64_t now) {
  PACE_ASSIGN_OR_RETURN(FleetEffects fx, core_.Attach(robot_id, std::move(link), now));
  Run(std::move(fx));
  if (shared()) MarkForSync({robot_id}, /*with_stops=*/true);
  return Status::Ok();
}

FleetEffects FleetHub::Detach(const std::string& robot_id, const RobotLink* link, const std::string& why) {
  FleetEffects fx = core_.Detach(robot_id, link, why);
  if (shared() && !fx.events.empty()) core_.ReleaseIfDetached(robot_id);
  return fx;
}

void FleetHub::OnReplicaMessage(const std::string& channel, const std::string& message) {
  try {
    HandleReplicaMessage(channel, message);
  } catch (const std::exception& e) {  // a field of the wrong type in a JSON body
    spdlog::warn("fleet: bad replica message on {} ({}): {}", channel, e.what(), message.substr(0, 80));
  }
}

void FleetHub::HandleReplicaMessage(const std::string& channel, const std::string& message) {
  // A kind, a tab, then its body. "sync" (on this replica's channel), tab-separated robot ids: read their
  // notes and stops from the store again. "stops" (on "fleet"), a JSON array of {robot, engaged, reason,
  // revision}: stops another replica set, pushed here to the robots this replica holds. "event" (on
  // "events"), a JSON FleetEvent with its sender: for this replica's watchers, unless it sent it. "close" (on
  // this replica's channel), robot, replica: the robot has connected to that replica since; its stream here
  // is closed.
  const size_t tab = message.find('\t');
  const std::string kind = message.substr(0, tab);
  const std::string body = tab == std::string::npos ? "" : message.substr(tab + 1);
  // The tab-separated fields of the body: robot ids ("sync"), or robot and new holder ("close").
  std::vector<std::string> fields;
  for (std::string& f : SplitFields(body, '\t')) {
    if (!f.empty()) fields.push_back(std::move(f));
  }
  if (kind == "sync") {
    MarkForSync(fields, /*with_stops=*/false);
    return;
  }
  if (kind == "close" && fields.size() == 2) {
    Run(core_.Supersede(fields[0], "superseded by a newer connection on replica \"" + fields[1] + "\""));
    return;
  }
  if (kind == "stops") {
    const nlohmann::json records = nlohmann::json::parse(body, nullptr, /*allow_exceptions=*/false);
    if (records.is_array()) {
      for (const nlohmann::json& r : records) {
        if (!r.is_object() || !r.value("robot", nlohmann::json()).is_string()) continue;
        const std::string robot = r["robot"].get<std::string>();
        const std::optional<RobotSnapshot> here = core_.Find(robot);
        if (!here || !here->connected) continue;
        const EstopRecord stop{r.value("engaged", false), r.value("reason", std::string()),
                               r.value("revision", uint64_t{0})};
        Run(core_.Adopt(robot, {}, stop));
      }
      return;
    }
  }
  if (kind == "event") {
    const nlohmann::json j = nlohmann::json::parse(body, nullptr, /*allow_exceptions=*/false);
    if (j.is_object() && j.value("from", std::string()) != options_.replica_id) {
      const int type = j.value("type", 0);
      if (type >= static_cast<int>(FleetEventType::kConnected) &&
          type <= static_cast<int>(FleetEventType::kEmergencyStop)) {
        FleetEvent e;
        e.type = static_cast<FleetEventType>(type);
        e.robot_id = j.value("robot", std::string());
        e.instruction_id = j.value("instruction", std::string());
        e.stamp_unix_ns = j.value("stamp", int64_t{0});
        e.message = j.value("message", std::string());
        e.latency_ms = j.value("latency_ms", 0.0);
        if (events_ != nullptr) events_->Publish(e);
      }
    }
    if (j.is_object()) return;
  }
  spdlog::warn("fleet: unknown replica message on {}: {}", channel, message.substr(0, 80));
}

void FleetHub::MarkForSync(const std::vector<std::string>& robots, bool with_stops) {
  {
    std::lock_guard<std::mutex> lock(sync_mu_);
    to_sync_.insert(robots.begin(), robots.end());
    sync_stops_ = sync_stops_ || with_stops;
  }
  sync_cv_.notify_one();
}

// Reads each marked robot that is attached here from the store (its active notes, and the stops of them
// all in one read) and adopts what is newer. A read that fails is logged and tried again 1 s later.
void FleetHub::SyncLoop() {
  std::unique_lock<std::mutex> lock(sync_mu_);
  for (;;) {
    sync_cv_.wait(lock, [&] { return stop_sync_ || !to_sync_.empty(); });
    if (stop_sync_) return;
    std::set<std::string> robots = std::move(to_sync_);
    to_sync_.clear();
    const bool with_stops = sync_stops_;
    sync_stops_ = false;
    lock.unlock();
    std::vector<std::string> here;
    for (const std::string& id : robots) {
      if (core_.HoldsStream(id)) here.push_back(id);
    }
    bool failed = false;
    if (!here.empty()) {
      StatusOr<std::map<std::string, EstopRecord>> stops = std::map<std::string, EstopRecord>{};
      if (with_stops) stops = store_->LoadEstops();
      if (!stops.ok()) {
        spdlog::error("fleet: cannot read the emergency stops: {}", stops.status().ToString());
        failed = true;
      }
      for (const std::string& id : here) {
        StatusOr<std::vector<TrackedNote>> notes = store_->LoadActiveNotesOf(id);
        if (!notes.ok()) {
          spdlog::error("fleet: cannot read the notes of {}: {}", id, notes.status().ToString());
          failed = true;
          continue;
        }
        std::optional<EstopRecord> stop;
        if (stops.ok()) {
          if (auto s = stops->find(id); s != stops->end()) stop = s->second;
        }
        Run(core_.Adopt(id, *std::move(notes), stop));
      }
    }
    lock.lock();
    if (failed) {
      to_sync_.insert(here.begin(), here.end());
      sync_stops_ = sync_stops_ || with_stops;
      sync_cv_.wait_for(lock, std::chrono::seconds(1), [&] { return stop_sync_; });
    }
  }
}

StatusOr<EstopOutcome> FleetHub::EmergencyStop(bool engage, const std::string& reason, bool all_robots,
                                               const std::vector<std::string>& robot_ids) {
  // With replicas, every robot that has had a presence is known here first, so all_robots stops the robots
  // only other replicas have seen too (their holders get the records announced below).
  if (all_robots) LearnPresent();
  const std::vector<std::string> targets = core_.Targets(all_robots, robot_ids);
  if (targets.empty()) return InvalidArgumentError("no robots addressed (robot_ids or all_robots)");
  EstopOutcome out;
  const int64_t now = UnixNowNs();
  FleetEffects fx = core_.EmergencyStop(engage, reason, targets, now, &out.robot_ids);
  std::vector<std::pair<std::string, EstopRecord>> stops = std::move(fx.estops);
  fx.estops.clear();
  // The stops reach the robots (Run makes link stops first) before anything asks the store: which robots
  // another replica holds, then the records.
  Run(std::move(fx));
  for (auto& [robot, p] : HeldElsewhere(targets)) out.elsewhere[robot] = p.replica;
  // A robot only another replica has seen is made known here, so that its stop is recorded too.
  std::vector<std::string> unknown;
  for (const auto& [robot, replica] : out.elsewhere) {
    if (std::find(out.robot_ids.begin(), out.robot_ids.end(), robot) == out.robot_ids.end()) {
      core_.Learn(robot);
      unknown.push_back(robot);
    }
  }
  if (!unknown.empty()) {
    FleetEffects more = core_.EmergencyStop(engage, reason, unknown, now, &out.robot_ids);
    for (auto& s : more.estops) stops.push_back(std::move(s));
    more.estops.clear();
    Run(std::move(more));
  }
  // The replicas holding the others get the stops themselves (no store read on their side), before the
  // records are written here: a stop waits for nothing it does not need.
  if (shared() && !out.elsewhere.empty()) {
    nlohmann::json records = nlohmann::json::array();
    for (const auto& [robot, stop] : stops) {
      if (!out.elsewhere.count(robot)) continue;
      records.push_back({{"robot", robot},
                         {"engaged", stop.engaged},
                         {"reason", stop.reason},
                         {"revision", stop.revision}});
    }
    out.announced = store_->Publish("fleet", "stops\t" + records.dump());
    if (!out.announced.ok())
      spdlog::error("fleet: emergency stop not announced: {}", out.announced.ToString());
  }
  for (const auto& [robot, stop] : stops) {
    Status s = store_->SaveEstop(robot, stop);
    if (!s.ok()) {
      spdlog::error("fleet: emergency stop for {} not recorded: {}", robot, s.ToString());
      if (out.stored.ok()) out.stored = s.WithPrefix("emergency stop for \"" + robot + "\" not recorded");
    }
  }
  return out;
}

void FleetHub::StartExpiryClock() {
  if (shared()) {
    presence_ = std::thread([this] { PresenceLoop(); });
    sync_ = std::thread([this] { SyncLoop(); });
    const Status s = store_->Subscribe(
        {"replica:" + options_.replica_id, "fleet", "events"},
        [this](const std::string& channel, const std::string& message) {
          OnReplicaMessage(channel, message);
        },
        [this] {
          // (Re)subscribed: what was announced while the subscription was down is read from the store.
          std::vector<std::string> held;
          for (const RobotSnapshot& r : core_.List()) {
            if (r.connected) held.push_back(r.robot_id);
          }
          MarkForSync(held, /*with_stops=*/true);
        });
    if (!s.ok()) spdlog::error("fleet: no subscription to the other replicas: {}", s.ToString());
  }
  clock_ = std::thread([this] {
    std::unique_lock<std::mutex> lock(clock_mu_);
    const auto period = std::chrono::milliseconds(options_.expiry_period_ms);
    while (!clock_cv_.wait_for(lock, period, [&] { return stop_clock_; })) {
      lock.unlock();
      Run(core_.Expire(UnixNowNs()));
      for (const std::shared_ptr<RobotLink>& link : core_.Links()) link->Tick();
      lock.lock();
    }
  });
}

void FleetHub::LearnPresent() {
  if (!shared()) return;
  StatusOr<std::vector<std::string>> present = store_->ListPresent();
  if (!present.ok()) {
    spdlog::error("fleet: cannot list the robots other replicas hold: {}", present.status().ToString());
    return;
  }
  for (const std::string& id : *present) core_.Learn(id);
}

std::map<std::string, RobotPresence> FleetHub::HeldElsewhere(const std::vector<std::string>& ids) {
  std::map<std::string, RobotPresence> out;
  if (options_.replica_id.empty() || !store_->shared()) return out;
  std::vector<std::string> absent;
  for (const std::string& id : ids) {
    const std::optional<RobotSnapshot> here = core_.Find(id);
    if (!here || !here->connected) absent.push_back(id);
  }
  if (absent.empty()) return out;
  StatusOr<std::map<std::string, RobotPresence>> present = store_->LoadPresence(absent);
  if (!present.ok()) {
    spdlog::error("fleet: cannot read robot presence: {}", present.status().ToString());
    return out;
  }
  for (auto& [id, p] : *present) {
    if (p.replica != options_.replica_id) out[id] = std::move(p);
  }
  return out;
}

// Once a period: the robots this replica holds are written with a fresh expiry; one it held the period
// before and holds no more is cleared (if it is still this replica's entry). On its own thread, so a slow
// store delays nothing else; at shutdown every entry of this replica is cleared.
void FleetHub::PresenceLoop() {
  std::set<std::string> published;
  const int ttl_ms = 5 * options_.presence_period_ms;
  std::unique_lock<std::mutex> lock(clock_mu_);
  for (;;) {
    const bool stopping = stop_clock_;
    lock.unlock();
    std::vector<std::pair<std::string, RobotPresence>> held;
    std::set<std::string> now_held;
    if (!stopping) {
      for (const RobotSnapshot& r : core_.List()) {
        if (!r.connected) continue;
        held.push_back(
            {r.robot_id, {options_.replica_id, r.last_seen_unix_ns, r.observed, r.pose, r.velocity}});
        now_held.insert(r.robot_id);
      }
    }
    // The newest connection wins across replicas as within one: a robot that has attached here since the
    // last period and whose entry still names another replica is held there by an older stream, which
    // that replica is told to close. Read and written on this one thread, so the entry read is never this
    // replica's own write.
    std::vector<std::string> fresh;
    for (const std::string& id : now_held) {
      if (!published.count(id)) fresh.push_back(id);
    }
    if (!fresh.empty()) {
      StatusOr<std::map<std::string, RobotPresence>> present = store_->LoadPresence(fresh);
      if (present.ok()) {
        for (const auto& [id, p] : *present) {
          if (p.replica == options_.replica_id) continue;
          const Status told =
              store_->Publish("replica:" + p.replica, "close\t" + id + "\t" + options_.replica_id);
          if (!told.ok())
            spdlog::error("fleet: replica {} not told to close {}: {}", p.replica, id, told.ToString());
        }
      } else {
        spdlog::error("fleet: cannot read robot presence: {}", present.status().ToString());
      }
    }
    if (Status s = store_->SavePresence(held, ttl_ms); !s.ok()) {
      spdlog::error("fleet: robot presence not written: {}", s.ToString());
    }
    for (const std::string& id : published) {
      if (now_held.count(id)) continue;
      if (Status s = store_->ClearPresence(id, options_.replica_id); !s.ok()) {
        spdlog::error("fleet: presence of {} not cleared: {}", id, s.ToString());
      }
    }
    published = std::move(now_held);
    lock.lock();
    if (stopping) return;
    clock_cv_.wait_for(lock, std::chrono::milliseconds(options_.presence_period_ms),
                       [&] { return stop_clock_; });
  }
}

void FleetHub::StopClock() {
  {
    std::lock_guard<std::mutex> lock(clock_mu_);
    stop_clock_ = true;
  }
  clock_cv_.notify_all();
  if (clock_.joinable()) clock_.join();
  if (presence_.joinable()) presence_.join();
  store_->Unsubscribe();
  {
    std::lock_guard<std::mutex> lock(sync_mu_);
    stop_sync_ = true;
  }
  sync_cv_.notify_all();
  if (sync_.joinable()) sync_.join();
}

void FleetHub::Shutdown() {
  StopClock();
  Run(core_.CloseAll(StatusCode::kUnavailable, "server is shutting down"));
  StopWriter();  // writes what is queued; later effects are written on their own thread
}

}  // namespace pace::server
