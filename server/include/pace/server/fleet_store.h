// pace/server/fleet_store.h — where the Fleet service keeps what must outlive a process: the ledger of
// accepted notes and their states, the append-only audit log, latched emergency stops.
//
// The fleet core (pace/server/fleet_core.h) never calls a store: its transitions return the writes to make
// (FleetEffects) and FleetHub makes them after the registry lock is released. Writes for one note can
// therefore reach the store from two threads in either order; each note and each stop carries a revision
// that only grows, and a store keeps a record only when its revision is at least the stored one, so the
// stored state is the latest whatever the order of arrival.
//
// Implementations: the embedded SQLite store (pace/server/sqlite_fleet_store.h), the default. A store
// shared by several replicas (Redis) implements the same interface (server/README.md, "Several replicas").
//
//   std::unique_ptr<FleetStore> store = *OpenSqliteFleetStore("pace-fleet.db");
//   PACE_RETURN_IF_ERROR(store->SaveNote(note));
//   StatusOr<std::vector<TrackedNote>> active = store->LoadActiveNotes();
//
// Threading: implementations are thread-safe.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "pace/core/pose.h"
#include "pace/core/status.h"
#include "pace/server/fleet_instructions.h"

namespace pace::server {

struct AuditEntry {
  int64_t stamp_unix_ns = 0;
  std::string actor;   // "supervisor", a robot id, "server"
  std::string action;  // "send", "deliver", "ack", "expire", "retire", "estop", "estop-clear"
  std::string instruction_id;
  std::string robot_id;
  std::string outcome;  // a DeliveryState name or "ok"
  std::string detail;
};

struct EstopRecord {
  bool engaged = false;
  std::string reason;
  uint64_t revision = 0;  // bumped on every change; see the header comment
};

// Which replica holds a robot's stream, for the replicas that share a store (server/README.md, "Several
// replicas"): written by the holder about once a second, gone when it expires or the holder clears it.
struct RobotPresence {
  std::string replica;            // FleetHubOptions::replica_id of the holder
  int64_t last_seen_unix_ns = 0;  // the holder's clock
  bool observed = false;          // pose and velocity are from an accepted observation
  Pose2D pose;
  Twist2D velocity;
};

class FleetStore {
 public:
  virtual ~FleetStore() = default;

  // Presence. A store that is not shared (SQLite: one process) keeps none; these are then no-ops.
  virtual bool shared() const { return false; }
  // Writes each robot's presence, expiring after ttl_ms unless written again.
  virtual Status SavePresence(const std::vector<std::pair<std::string, RobotPresence>>& present, int ttl_ms) {
    (void)present;
    (void)ttl_ms;
    return Status::Ok();
  }
  // Removes the robot's presence if `replica` still holds it (a newer holder's stays).
  virtual Status ClearPresence(const std::string& robot_id, const std::string& replica) {
    (void)robot_id;
    (void)replica;
    return Status::Ok();
  }
  // The presence of those of `robot_ids` that have one.
  virtual StatusOr<std::map<std::string, RobotPresence>> LoadPresence(
      const std::vector<std::string>& robot_ids) {
    (void)robot_ids;
    return std::map<std::string, RobotPresence>{};
  }

  // Messages between the replicas that share the store (Redis pub/sub; none for a store that is not
  // shared). Channel names are the caller's; the store puts its key prefix before them. A message reaches
  // the replicas subscribed at that moment only: one that is reconnecting misses it, which is why
  // on_subscribed runs after every (re)subscription, for the caller to read the ledger again.
  using MessageHandler = std::function<void(const std::string& channel, const std::string& message)>;
  virtual Status Publish(const std::string& channel, const std::string& message) {
    (void)channel;
    (void)message;
    return Status::Ok();
  }
  // Delivers the messages of `channels` on a thread of the store's own, reconnecting with backoff, until
  // Unsubscribe() or the store's destruction. One subscription per store.
  virtual Status Subscribe(const std::vector<std::string>& channels, MessageHandler on_message,
                           std::function<void()> on_subscribed) {
    (void)channels;
    (void)on_message;
    (void)on_subscribed;
    return Status::Ok();
  }
  virtual void Unsubscribe() {}

  // Every robot that has had a presence on this store (held now or not), so that a replica can list and
  // address robots only other replicas have seen.
  virtual StatusOr<std::vector<std::string>> ListPresent() { return std::vector<std::string>{}; }

  // Insert, or replace the stored note when note.revision >= the stored revision (else a no-op).
  virtual Status SaveNote(const TrackedNote& note) = 0;
  virtual StatusOr<std::optional<TrackedNote>> LoadNote(const std::string& instruction_id,
                                                        const std::string& robot_id) = 0;
  // Notes in an active state (accepted, delivered, acknowledged), oldest issue first.
  virtual StatusOr<std::vector<TrackedNote>> LoadActiveNotes() = 0;
  // The active notes of one robot, oldest issue first (LoadActiveNotes filtered, unless a store does
  // better).
  virtual StatusOr<std::vector<TrackedNote>> LoadActiveNotesOf(const std::string& robot_id) {
    PACE_ASSIGN_OR_RETURN(std::vector<TrackedNote> all, LoadActiveNotes());
    std::vector<TrackedNote> out;
    for (TrackedNote& n : all) {
      if (n.robot_id == robot_id) out.push_back(std::move(n));
    }
    return out;
  }
  virtual Status Audit(const AuditEntry& entry) = 0;
  virtual StatusOr<std::vector<AuditEntry>> ReadAudit() = 0;  // in the order written
  // Insert, or replace when estop.revision >= the stored revision (else a no-op).
  virtual Status SaveEstop(const std::string& robot_id, const EstopRecord& estop) = 0;
  virtual StatusOr<std::map<std::string, EstopRecord>> LoadEstops() = 0;
};

}  // namespace pace::server
