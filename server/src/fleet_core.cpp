#include "pace/server/fleet_core.h"

#include <algorithm>

#include "pace/core/clock.h"

namespace pace::server {
namespace {

FleetEvent Event(FleetEventType type, const std::string& robot_id, const std::string& instruction_id,
                 int64_t now, std::string message, double latency_ms = 0.0) {
  return FleetEvent{type, robot_id, instruction_id, now, std::move(message), latency_ms};
}

void Changed(TrackedNote* note, FleetEffects* fx) {
  ++note->revision;
  fx->notes.push_back(*note);
}

}  // namespace

void FleetEffects::Append(FleetEffects&& o) {
  auto move_all = [](auto& to, auto& from) {
    to.insert(to.end(), std::make_move_iterator(from.begin()), std::make_move_iterator(from.end()));
  };
  move_all(notes, o.notes);
  move_all(estops, o.estops);
  move_all(audit, o.audit);
  move_all(events, o.events);
  move_all(calls, o.calls);
  store_before_calls = store_before_calls || o.store_before_calls;
  move_all(released, o.released);
}

bool FleetEffects::empty() const {
  return notes.empty() && estops.empty() && audit.empty() && events.empty() && calls.empty() &&
         released.empty();
}

const char* NoteStateName(NoteState s) {
  switch (s) {
    case NoteState::kAccepted:
      return "DELIVERY_STATE_ACCEPTED";
    case NoteState::kDelivered:
      return "DELIVERY_STATE_DELIVERED";
    case NoteState::kAcknowledged:
      return "DELIVERY_STATE_ACKNOWLEDGED";
    case NoteState::kRejected:
      return "DELIVERY_STATE_REJECTED";
    case NoteState::kExpired:
      return "DELIVERY_STATE_EXPIRED";
    case NoteState::kRetired:
      return "DELIVERY_STATE_RETIRED";
    case NoteState::kUnknownRobot:
      return "DELIVERY_STATE_UNKNOWN_ROBOT";
  }
  return "DELIVERY_STATE_UNSPECIFIED";
}

bool StepNote(TrackedNote* n, const NoteInput& in, FleetEffects* fx) {
  const std::string& robot = n->robot_id;
  const std::string& id = n->instruction_id;
  const auto audit = [&](const std::string& actor, const std::string& action, const std::string& detail) {
    fx->audit.push_back({in.now_unix_ns, actor, action, id, robot, NoteStateName(n->state), detail});
  };
  switch (in.kind) {
    case NoteInput::Kind::kAccept:
      // The reservation was stored before this step (FleetHub::Send): nothing to write but the audit row.
      if (n->state != NoteState::kAccepted) return false;
      audit(n->issued_by, "send", in.detail);
      return true;
    case NoteInput::Kind::kDeliver:
      if (n->state != NoteState::kAccepted) return false;
      n->state = NoteState::kDelivered;
      Changed(n, fx);
      audit("server", "deliver", "");
      fx->events.push_back(
          Event(FleetEventType::kInstructionDelivered, robot, id, in.now_unix_ns, "delivered"));
      return false;
    case NoteInput::Kind::kAck:
      if (!IsActive(n->state) || n->state == NoteState::kAcknowledged) return false;
      n->state = NoteState::kAcknowledged;
      Changed(n, fx);
      audit(robot, "ack", "");
      fx->events.push_back(
          Event(FleetEventType::kInstructionAcknowledged, robot, id, in.now_unix_ns, "acknowledged"));
      return false;
    case NoteInput::Kind::kTravel:
      // travelled_m is stored only when a bin or the passed set changes (server/README.md, "Durability").
      if (!AdvanceNote(n, in.travel_m)) return false;
      Changed(n, fx);
      if (n->state == NoteState::kRetired) {
        audit("server", "retire", "the robot passed the turn");
        fx->events.push_back(Event(FleetEventType::kInstructionRetired, robot, id, in.now_unix_ns, "passed"));
      }
      return true;
    case NoteInput::Kind::kExpire:
      if (!ExpireNote(n, in.now_unix_ns)) return false;
      Changed(n, fx);
      audit("server", "expire", "time-to-live ran out");
      fx->events.push_back(Event(FleetEventType::kInstructionExpired, robot, id, in.now_unix_ns, "expired"));
      return true;
  }
  return false;
}

FleetCore::FleetCore(FleetCoreOptions options, const std::vector<std::string>& configured)
    : options_(options) {
  for (const std::string& id : configured) robots_[id].configured = true;
}

size_t FleetCore::Restore(std::vector<TrackedNote> notes, const std::map<std::string, EstopRecord>& estops) {
  std::lock_guard<std::mutex> lock(mu_);
  size_t resumed = 0;
  for (TrackedNote& n : notes) {
    if (!IsActive(n.state)) continue;
    robots_[n.robot_id].notes.push_back(Note{std::move(n), /*committed=*/true});
    ++resumed;
  }
  for (const auto& [id, rec] : estops) robots_[id].estop = rec;
  return resumed;
}

FleetCore::Robot* FleetCore::FindLocked(const std::string& robot_id) {
  auto it = robots_.find(robot_id);
  return it == robots_.end() ? nullptr : &it->second;
}

std::vector<ActiveInstruction> FleetCore::ActiveLocked(const Robot& r) const {
  std::vector<ActiveInstruction> out;
  for (const Note& note : r.notes) {
    const TrackedNote& n = note.note;
    if (!note.committed || !IsActive(n.state)) continue;
    for (size_t i = 0; i < n.instructions.size(); ++i) {
      const double rem = RemainingM(n, i);
      if (rem < -kPassedMarginM) continue;
      ActiveInstruction a;
      a.instruction_id = n.instruction_id;
      a.instruction = n.instructions[i];
      a.instruction.distance_m = std::max(0.0, rem);  // inside the turn: it is here now
      a.instruction.distance = DistanceBinFromMeters(*a.instruction.distance_m);
      a.remaining_m = rem;
      a.expires_unix_ns = n.expires_unix_ns;
      a.state = n.state;
      out.push_back(std::move(a));
    }
  }
  return out;
}

void FleetCore::PushLocked(Robot& r, FleetEffects* fx) const {
  // Drop what is no longer active, then send the robot its whole list.
  r.notes.erase(
      std::remove_if(r.notes.begin(), r.notes.end(), [](const Note& n) { return !IsActive(n.note.state); }),
      r.notes.end());
  if (r.link == nullptr) return;
  LinkCall c;
  c.kind = LinkCall::Kind::kInstructions;
  c.link = r.link;
  c.instructions = ActiveLocked(r);
  for (const Note& n : r.notes) {
    if (n.committed) c.note_ids.push_back(n.note.instruction_id);
  }
  fx->calls.push_back(std::move(c));
}

StatusOr<FleetEffects> FleetCore::Attach(const std::string& robot_id, std::shared_ptr<RobotLink> link,
                                         int64_t now) {
  FleetEffects fx;
  std::lock_guard<std::mutex> lock(mu_);
  Robot* r = FindLocked(robot_id);
  if (r == nullptr) {
    if (options_.closed_membership) {
      return PermissionDeniedError("robot \"" + robot_id + "\" is not configured");
    }
    r = &robots_[robot_id];
  }
  if (r->link != nullptr && r->link != link) {
    // A reconnecting robot may arrive before its old stream is known dead: the newest connection wins.
    LinkCall c;
    c.kind = LinkCall::Kind::kClose;
    c.link = r->link;
    c.close = Status(StatusCode::kAborted, "superseded by a newer connection");
    fx.calls.push_back(std::move(c));
  }
  r->link = link;
  r->last_seen_ns = now;
  // A new stream's odometry is unknown until it reports: the robot may have driven while held by another
  // replica or offline, or restarted. Notes issued or adopted before then are marked at its first report.
  r->odometry_m.reset();
  if (r->estop.engaged) {
    LinkCall c;
    c.kind = LinkCall::Kind::kEmergencyStop;
    c.link = link;
    c.estop = r->estop;
    fx.calls.push_back(std::move(c));
  }
  LinkCall welcome;
  welcome.kind = LinkCall::Kind::kWelcome;
  welcome.link = link;
  fx.calls.push_back(std::move(welcome));
  PushLocked(*r, &fx);
  fx.events.push_back(Event(FleetEventType::kConnected, robot_id, "", now, "connected"));
  return fx;
}

FleetEffects FleetCore::Detach(const std::string& robot_id, const RobotLink* link, const std::string& why) {
  FleetEffects fx;
  std::lock_guard<std::mutex> lock(mu_);
  Robot* r = FindLocked(robot_id);
  if (r == nullptr || r->link.get() != link) return fx;  // already superseded
  fx.released.push_back(std::move(r->link));             // may be the link's last reference
  r->link = nullptr;
  r->odometry_m.reset();  // unknown until the next stream reports (see Attach)
  fx.events.push_back(Event(FleetEventType::kDisconnected, robot_id, "", UnixNowNs(),
                            why.empty() ? "disconnected" : "disconnected: " + why));
  return fx;
}

FleetEffects FleetCore::Observe(const std::string& robot_id, const RobotTelemetry& t, int64_t now,
                                std::vector<Instruction>* supervisor) {
  FleetEffects fx;
  std::lock_guard<std::mutex> lock(mu_);
  supervisor->clear();
  Robot* r = FindLocked(robot_id);
  if (r == nullptr) return fx;
  r->last_seen_ns = now;
  r->observed = true;
  r->pose = t.pose;
  r->velocity = t.velocity;
  const std::optional<double> previous = r->odometry_m;
  r->odometry_m = t.odometry_m;
  bool push = false;
  for (Note& n : r->notes) {
    // A reservation reaches no one: it travels once committed, from its mark (the odometry at issue).
    if (!n.committed) continue;
    // Travel since the note's mark (after a failover, the previous holder's), else since the previous
    // observation; a robot whose odometry restarted (lower value) counts as 0. The mark is set before the
    // step, so a stored note holds travelled_m and the odometry it corresponds to.
    const bool unmarked = !n.note.odometry_mark_m;
    const uint64_t revision = n.note.revision;
    const std::optional<double> from = unmarked ? previous : n.note.odometry_mark_m;
    const double travel = from ? std::max(0.0, t.odometry_m - *from) : 0.0;
    n.note.odometry_mark_m = t.odometry_m;
    push |= StepNote(&n.note, {NoteInput::Kind::kTravel, now, travel, ""}, &fx);
    // The first mark of a note issued where the odometry was unknown is stored at once: a replica that
    // takes the robot over ages the note from it (a later store may not be written before a crash).
    if (unmarked && n.note.revision == revision) Changed(&n.note, &fx);
    if (unmarked) fx.store_before_calls = true;
  }
  if (push) PushLocked(*r, &fx);
  for (const Note& n : r->notes) {
    if (!n.committed || !IsActive(n.note.state)) continue;
    for (const Instruction& in : CurrentInstructions(n.note)) supervisor->push_back(in);
  }
  return fx;
}

FleetEffects FleetCore::Delivered(const std::string& robot_id, const std::vector<std::string>& ids,
                                  int64_t now) {
  FleetEffects fx;
  std::lock_guard<std::mutex> lock(mu_);
  Robot* r = FindLocked(robot_id);
  if (r == nullptr) return fx;
  for (Note& n : r->notes) {
    if (!n.committed || std::find(ids.begin(), ids.end(), n.note.instruction_id) == ids.end()) continue;
    StepNote(&n.note, {NoteInput::Kind::kDeliver, now, 0.0, ""}, &fx);
  }
  return fx;
}

FleetEffects FleetCore::Acknowledged(const std::string& robot_id, const std::string& id, int64_t now) {
  FleetEffects fx;
  std::lock_guard<std::mutex> lock(mu_);
  Robot* r = FindLocked(robot_id);
  if (r == nullptr) return fx;
  for (Note& n : r->notes) {
    if (n.committed && n.note.instruction_id == id)
      StepNote(&n.note, {NoteInput::Kind::kAck, now, 0.0, ""}, &fx);
  }
  return fx;
}

FleetEffects FleetCore::RecordForecast(const std::string& robot_id, double latency_ms,
                                       const Pose2D& observation_pose, int64_t now) {
  FleetEffects fx;
  std::lock_guard<std::mutex> lock(mu_);
  Robot* r = FindLocked(robot_id);
  if (r == nullptr) return fx;
  r->last_forecast_ns = now;
  r->last_latency_ms = latency_ms;
  r->last_forecast_pose = observation_pose;
  if (latency_ms > options_.latency_alert_ms) {
    fx.events.push_back(Event(FleetEventType::kForecastLatencyAlert, robot_id, "", now,
                              "forecast took " + std::to_string(static_cast<int>(latency_ms)) + " ms",
                              latency_ms));
  }
  return fx;
}

FleetEffects FleetCore::Expire(int64_t now) {
  FleetEffects fx;
  std::lock_guard<std::mutex> lock(mu_);
  for (auto& [id, r] : robots_) {
    bool push = false;
    for (Note& n : r.notes) {
      if (n.committed) push |= StepNote(&n.note, {NoteInput::Kind::kExpire, now, 0.0, ""}, &fx);
    }
    if (push) PushLocked(r, &fx);
  }
  return fx;
}

FleetEffects FleetCore::CloseAll(StatusCode code, const std::string& why) {
  FleetEffects fx;
  std::lock_guard<std::mutex> lock(mu_);
  for (auto& [id, r] : robots_) {
    if (r.link == nullptr) continue;
    LinkCall c;
    c.kind = LinkCall::Kind::kClose;
    c.link = r.link;
    c.close = Status(code, why);
    fx.calls.push_back(std::move(c));
  }
  return fx;
}

std::vector<std::shared_ptr<RobotLink>> FleetCore::Links() const {
  std::vector<std::shared_ptr<RobotLink>> out;
  std::lock_guard<std::mutex> lock(mu_);
  for (const auto& [id, r] : robots_) {
    if (r.link != nullptr) out.push_back(r.link);
  }
  return out;
}

std::vector<std::string> FleetCore::Targets(bool all, const std::vector<std::string>& ids) const {
  std::vector<std::string> out;
  if (all) {
    std::lock_guard<std::mutex> lock(mu_);
    for (const auto& [id, r] : robots_) out.push_back(id);
    return out;
  }
  for (const std::string& id : ids) {
    if (std::find(out.begin(), out.end(), id) == out.end()) out.push_back(id);
  }
  return out;
}

std::vector<NoteResult> FleetCore::Reserve(
    const std::string& instruction_id, const std::vector<std::string>& targets,
    const std::vector<Instruction>& instructions, int64_t now, int64_t ttl_ns,
    const std::map<std::string, NoteState>& stored, const std::string& what, FleetEffects* fx,
    const std::map<std::string, std::vector<std::string>>* ledger_active) {
  std::vector<NoteResult> out;
  std::lock_guard<std::mutex> lock(mu_);
  for (const std::string& robot_id : targets) {
    NoteResult res;
    res.robot_id = robot_id;
    Robot* r = FindLocked(robot_id);
    if (r == nullptr) {
      res.state = NoteState::kUnknownRobot;
      res.message =
          options_.closed_membership ? "no such robot is configured" : "no robot with this id has connected";
      fx->audit.push_back(
          {now, "supervisor", "send", instruction_id, robot_id, NoteStateName(res.state), what});
      out.push_back(std::move(res));
      continue;
    }
    // Idempotence: a repeated id answers with the note's current state and changes nothing.
    auto mine = std::find_if(r->notes.begin(), r->notes.end(),
                             [&](const Note& n) { return n.note.instruction_id == instruction_id; });
    auto old = stored.find(robot_id);
    if (mine != r->notes.end() || old != stored.end()) {
      res.state = mine != r->notes.end() ? mine->note.state : old->second;
      res.message = "instruction_id already used: not applied again";
      out.push_back(std::move(res));
      continue;
    }
    int active = static_cast<int>(r->notes.size());  // all active or reserved
    if (ledger_active != nullptr) {
      if (auto in_ledger = ledger_active->find(robot_id); in_ledger != ledger_active->end()) {
        for (const std::string& id : in_ledger->second) {
          const bool here = std::any_of(r->notes.begin(), r->notes.end(),
                                        [&](const Note& n) { return n.note.instruction_id == id; });
          if (!here) ++active;
        }
      }
    }
    if (active >= options_.max_active_notes_per_robot) {
      res.state = NoteState::kRejected;
      res.message = "robot already has " + std::to_string(active) +
                    " pending instructions (max_active_notes_per_robot)";
      fx->audit.push_back({now, "supervisor", "send", instruction_id, robot_id, NoteStateName(res.state),
                           what + ": " + res.message});
      out.push_back(std::move(res));
      continue;
    }
    TrackedNote n;
    n.instruction_id = instruction_id;
    n.robot_id = robot_id;
    n.issued_by = "supervisor";
    n.instructions = instructions;
    n.issued_unix_ns = now;
    n.expires_unix_ns = now + ttl_ns;
    n.state = NoteState::kAccepted;
    n.revision = 1;
    n.odometry_mark_m = r->odometry_m;  // its distances refer to where the robot is now
    r->notes.push_back(Note{n, /*committed=*/false});
    res.state = NoteState::kAccepted;
    res.reserved = std::move(n);
    out.push_back(std::move(res));
  }
  return out;
}

FleetEffects FleetCore::Commit(const std::string& instruction_id, const std::string& robot_id,
                               const Status& stored, const std::string& what, int64_t now) {
  FleetEffects fx;
  std::lock_guard<std::mutex> lock(mu_);
  Robot* r = FindLocked(robot_id);
  if (r == nullptr) return fx;
  auto it = std::find_if(r->notes.begin(), r->notes.end(), [&](const Note& n) {
    return !n.committed && n.note.instruction_id == instruction_id;
  });
  if (it == r->notes.end()) return fx;
  if (!stored.ok()) {
    r->notes.erase(it);  // not stored = not accepted
    return fx;
  }
  it->committed = true;
  if (StepNote(&it->note, {NoteInput::Kind::kAccept, now, 0.0, what}, &fx)) PushLocked(*r, &fx);
  return fx;
}

FleetEffects FleetCore::EmergencyStop(bool engage, const std::string& reason,
                                      const std::vector<std::string>& targets, int64_t now,
                                      std::vector<std::string>* stopped) {
  FleetEffects fx;
  std::lock_guard<std::mutex> lock(mu_);
  for (const std::string& robot_id : targets) {
    Robot* r = FindLocked(robot_id);
    if (r == nullptr) continue;
    const uint64_t now_us = now > 0 ? static_cast<uint64_t>(now / 1000) : 0;
    r->estop = EstopRecord{engage, reason, std::max(r->estop.revision + 1, now_us)};
    if (r->link) {
      LinkCall c;
      c.kind = LinkCall::Kind::kEmergencyStop;
      c.link = r->link;
      c.estop = r->estop;
      fx.calls.push_back(std::move(c));
    }
    fx.estops.emplace_back(robot_id, r->estop);
    fx.audit.push_back({now, "supervisor", engage ? "estop" : "estop-clear", "", robot_id, "ok", reason});
    fx.events.push_back(
        Event(FleetEventType::kEmergencyStop, robot_id, "", now, engage ? "engaged: " + reason : "cleared"));
    stopped->push_back(robot_id);
  }
  return fx;
}

FleetEffects FleetCore::Adopt(const std::string& robot_id, std::vector<TrackedNote> notes,
                              const std::optional<EstopRecord>& estop) {
  FleetEffects fx;
  std::lock_guard<std::mutex> lock(mu_);
  Robot* r = FindLocked(robot_id);
  if (r == nullptr) return fx;
  if (estop && estop->revision > r->estop.revision) {
    r->estop = *estop;
    if (r->link) {  // no event: the replica that set the stop announced it
      LinkCall c;
      c.kind = LinkCall::Kind::kEmergencyStop;
      c.link = r->link;
      c.estop = r->estop;
      fx.calls.push_back(std::move(c));
    }
  }
  bool changed = false;
  for (TrackedNote& n : notes) {
    if (n.robot_id != robot_id || !IsActive(n.state)) continue;
    auto same = std::find_if(r->notes.begin(), r->notes.end(),
                             [&](const Note& o) { return o.note.instruction_id == n.instruction_id; });
    TrackedNote* adopted = nullptr;
    if (same == r->notes.end()) {
      r->notes.push_back(Note{std::move(n), /*committed=*/true});
      adopted = &r->notes.back().note;
    } else if (same->committed && n.revision > same->note.revision) {
      same->note = std::move(n);
      adopted = &same->note;
    }
    if (adopted == nullptr) continue;
    changed = true;
    // Issued where the robot's odometry was unknown (through another replica, or while it was offline):
    // its distances refer to where the robot is now, and that mark is stored so that the next holder can
    // age it after a failover.
    if (!adopted->odometry_mark_m && r->odometry_m) {
      adopted->odometry_mark_m = r->odometry_m;
      Changed(adopted, &fx);
      fx.store_before_calls = true;
    }
  }
  if (changed) {
    std::stable_sort(r->notes.begin(), r->notes.end(), [](const Note& a, const Note& b) {
      return a.note.issued_unix_ns < b.note.issued_unix_ns;
    });
    PushLocked(*r, &fx);
  }
  return fx;
}

bool FleetCore::HoldsStream(const std::string& robot_id) const {
  std::lock_guard<std::mutex> lock(mu_);
  auto it = robots_.find(robot_id);
  return it != robots_.end() && it->second.link != nullptr;
}

FleetEffects FleetCore::Supersede(const std::string& robot_id, const std::string& why) {
  FleetEffects fx;
  std::lock_guard<std::mutex> lock(mu_);
  Robot* r = FindLocked(robot_id);
  if (r == nullptr || r->link == nullptr) return fx;
  LinkCall c;
  c.kind = LinkCall::Kind::kClose;
  c.link = r->link;
  c.close = Status(StatusCode::kAborted, why);
  fx.calls.push_back(std::move(c));
  return fx;
}

void FleetCore::Learn(const std::string& robot_id) {
  std::lock_guard<std::mutex> lock(mu_);
  if (FindLocked(robot_id) == nullptr && !options_.closed_membership) robots_[robot_id];
}

bool FleetCore::ReleaseIfDetached(const std::string& robot_id) {
  std::lock_guard<std::mutex> lock(mu_);
  Robot* r = FindLocked(robot_id);
  if (r == nullptr || r->link != nullptr) return false;
  r->notes.erase(std::remove_if(r->notes.begin(), r->notes.end(), [](const Note& n) { return n.committed; }),
                 r->notes.end());
  return true;
}

RobotSnapshot FleetCore::SnapshotLocked(const std::string& id, const Robot& r) const {
  RobotSnapshot s;
  s.robot_id = id;
  s.connected = r.link != nullptr;
  s.last_seen_unix_ns = r.last_seen_ns;
  s.observed = r.observed;
  s.pose = r.pose;
  s.velocity = r.velocity;
  s.instructions = ActiveLocked(r);
  s.last_forecast_unix_ns = r.last_forecast_ns;
  s.forecast_latency_ms = r.last_latency_ms;
  s.forecast_pose = r.last_forecast_pose;
  s.emergency_stopped = r.estop.engaged;
  return s;
}

std::vector<RobotSnapshot> FleetCore::List() const {
  std::lock_guard<std::mutex> lock(mu_);
  std::vector<RobotSnapshot> out;
  for (const auto& [id, r] : robots_) out.push_back(SnapshotLocked(id, r));
  return out;
}

std::optional<RobotSnapshot> FleetCore::Find(const std::string& robot_id) const {
  std::lock_guard<std::mutex> lock(mu_);
  auto it = robots_.find(robot_id);
  if (it == robots_.end()) return std::nullopt;
  return SnapshotLocked(it->first, it->second);
}

}  // namespace pace::server
