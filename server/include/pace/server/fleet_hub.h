// pace/server/fleet_hub.h — the fleet core (fleet_core.h) with its store, its watchers and its clock:
// everything the Fleet service does except speaking gRPC.
//
// FleetHub owns a FleetCore and a FleetStore and makes the effects the core returns (Run): emergency stops
// and closes on robot links first, then the store writes are queued, then the events go to the
// FleetEventSink (the watchers), then the other calls on robot links. The queued writes are made by one
// writer thread, so no gRPC thread waits for the store (a hanging Redis holds only that thread); it keeps
// the newest revision of each note and stop (the store would ignore older ones) and every audit row (up to
// kMaxPendingAudit waiting; beyond that the oldest are dropped and counted in the log). The two writes a
// supervisor waits for are made on the caller's thread: the note SendInstruction accepts (before it
// answers, before the robot hears of it) and the stop EmergencyStop records (after the robots have it). It
// runs the clock (every 100 ms: note ttls, and each robot link's Tick) and the two supervisor operations that
// need the store in the middle of a transition (Send, EmergencyStop). The gRPC layer (fleet_service.cpp)
// converts messages and calls these.
//
//   auto hub = FleetHub::Create(options, auth.robot_ids(), *OpenSqliteFleetStore(path), &watchers);
//   StatusOr<NoteOutcome> sent = (*hub)->Send(request);
//   (*hub)->Run((*hub)->core().Acknowledged("rover-1", "n-1", UnixNowNs()));
//   (*hub)->Shutdown();                              // stops the clock, closes every robot link
//
// Store failures, one policy: a failed write is logged and reported, never retried in the background.
// SendInstruction reports the robot REJECTED with the store's message (not stored = not accepted, and a
// caller-chosen id the store cannot look up is not accepted either);
// EmergencyStop has already reached every connected robot when it reports the failure (EstopOutcome).
// A failed write of a later state (delivered, acknowledged, retired, expired) or of the audit log is
// logged; the in-memory state goes on.
//
// Threading: every method is thread-safe; Run may be called from any thread holding no fleet lock.
#pragma once

#include <atomic>
#include <condition_variable>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "pace/core/instruction.h"
#include "pace/core/status.h"
#include "pace/server/fleet_core.h"
#include "pace/server/fleet_store.h"

namespace pace::server {

// Where fleet events go (every watcher of this process, or a channel shared by several replicas).
class FleetEventSink {
 public:
  virtual ~FleetEventSink() = default;
  virtual void Publish(const FleetEvent& event) = 0;
};

struct FleetHubOptions {
  FleetCoreOptions core;
  double max_instruction_ttl_s = 600.0;  // SendInstruction ttl_s above this is refused
  int expiry_period_ms = 100;            // how often ttls are checked (a note expires at most this late)
  // Presence, with a store that replicas share (FleetStore::shared): this replica's name, and how often it
  // writes which robots it holds (each entry expires after 5 periods unless written again). Empty: none.
  std::string replica_id;
  int presence_period_ms = 1000;
};

// One SendInstruction, already parsed.
struct NoteRequest {
  std::string instruction_id;  // empty = the hub assigns one
  bool all_robots = false;
  std::vector<std::string> robot_ids;
  std::vector<Instruction> instructions;  // as parsed, at least one
  double ttl_s = 0.0;
  std::string what;  // for the audit log: the text in quotes, or "symbolic"
};

struct NoteOutcome {
  std::string instruction_id;
  std::vector<NoteResult> results;  // one per robot addressed, in order (`reserved` cleared)
};

struct EstopOutcome {
  std::vector<std::string> robot_ids;  // robots whose stop state was set
  Status stored;                       // the store's error when the stop could not be recorded
  // Robots whose stream another replica holds, with its name: their stop is recorded here and announced
  // to the other replicas, and the holder pushes it (server/README.md, "Several replicas").
  std::map<std::string, std::string> elsewhere;
  Status announced;  // the error when the announcement to the other replicas failed
};

class FleetHub {
 public:
  // Restores the store's active notes and stops into the core.
  static StatusOr<std::unique_ptr<FleetHub>> Create(const FleetHubOptions& options,
                                                    const std::vector<std::string>& configured_robots,
                                                    std::unique_ptr<FleetStore> store,
                                                    FleetEventSink* events);
  ~FleetHub();

  FleetCore& core() { return core_; }
  FleetStore& store() { return *store_; }

  static constexpr size_t kMaxPendingAudit = 100000;

  // Makes `fx`: stops and closes on links, queues the store writes, events, the other link calls.
  void Run(FleetEffects fx);
  // Waits until every write queued so far has been made (tests; shutdown).
  void Flush();

  // INVALID_ARGUMENT naming max_instruction_ttl_s unless 0 < ttl_s <= it.
  Status CheckTtl(double ttl_s) const;
  // INVALID_ARGUMENT for a bad ttl or no robot addressed. Per robot: ACCEPTED (stored and on its way),
  // REJECTED (too many pending, or the store failed: its message), UNKNOWN_ROBOT, or the state of an
  // earlier note with the same id.
  StatusOr<NoteOutcome> Send(const NoteRequest& request);
  // INVALID_ARGUMENT when no robot is addressed. With replicas sharing a store, the stop of a robot
  // another replica holds is recorded here and announced to that replica, which pushes it; all_robots
  // covers every robot that has had a presence on the shared store (LearnPresent).
  StatusOr<EstopOutcome> EmergencyStop(bool engage, const std::string& reason, bool all_robots,
                                       const std::vector<std::string>& robot_ids);

  void StartExpiryClock();

  // A robot stream attached or detached (the core's Attach / Detach, then, with replicas sharing a store,
  // the ledger: an attached robot is given what the store holds for it, a detached one's notes are left
  // to the ledger and the next replica that holds it). Attach makes the effects itself, before the store
  // is read, so the robot's first list cannot arrive after the one read from the store.
  Status Attach(const std::string& robot_id, std::shared_ptr<RobotLink> link, int64_t now);
  FleetEffects Detach(const std::string& robot_id, const RobotLink* link, const std::string& why);

  // Robots of `ids` whose stream another replica holds now (not this one), with their presence. Empty
  // without presence, or when the store cannot be read (logged).
  std::map<std::string, RobotPresence> HeldElsewhere(const std::vector<std::string>& ids);
  // With replicas sharing a store: makes every robot that has had a presence known here (FleetCore::Learn),
  // so ListRobots and all_robots cover robots only other replicas have seen. Logged when the store fails.
  void LearnPresent();
  const std::string& replica_id() const { return options_.replica_id; }
  // Stops the clock, closes every robot link (UNAVAILABLE) and writes what is queued; writes after it are
  // made on the caller's thread. Idempotent.
  void Shutdown();

 private:
  FleetHub(const FleetHubOptions& options, const std::vector<std::string>& configured,
           std::unique_ptr<FleetStore> store, FleetEventSink* events);
  void StopClock();
  void Write(std::vector<TrackedNote> notes, std::vector<std::pair<std::string, EstopRecord>> estops,
             std::vector<AuditEntry> audit);
  void WriteNow(const std::vector<TrackedNote>& notes,
                const std::vector<std::pair<std::string, EstopRecord>>& estops,
                const std::vector<AuditEntry>& audit);  // logs failures
  void WriterLoop();
  bool PendingLocked() const;
  void StopWriter();

  const FleetHubOptions options_;
  FleetCore core_;
  std::unique_ptr<FleetStore> store_;
  FleetEventSink* const events_;
  std::atomic<uint64_t> next_id_{1};
  std::mutex clock_mu_;
  std::condition_variable clock_cv_;
  bool stop_clock_ = false;
  std::thread clock_;
  std::thread presence_;  // PresenceLoop, with the clock, when there is presence
  void PresenceLoop();

  // Replicas sharing a store: messages from the others mark robots to read from the store again, and one
  // thread (SyncLoop) reads them and adopts what it finds into the core, so no gRPC thread and not the
  // subscription's waits for the store.
  bool shared() const { return !options_.replica_id.empty() && store_->shared(); }
  void OnReplicaMessage(const std::string& channel, const std::string& message);
  void HandleReplicaMessage(const std::string& channel, const std::string& message);  // may throw
  // with_stops: read their latched stops too (a robot attaching, a resubscription), not only their notes.
  void MarkForSync(const std::vector<std::string>& robots, bool with_stops);
  void SyncLoop();
  std::mutex sync_mu_;
  std::condition_variable sync_cv_;
  std::set<std::string> to_sync_;
  bool sync_stops_ = false;
  bool stop_sync_ = false;
  std::thread sync_;

  std::mutex write_mu_;
  std::condition_variable write_cv_;                                          // something to write, or stop
  std::condition_variable idle_cv_;                                           // the writer is idle
  std::map<std::pair<std::string, std::string>, TrackedNote> pending_notes_;  // (id, robot): newest
  std::map<std::string, EstopRecord> pending_estops_;                         // robot: newest
  std::deque<AuditEntry> pending_audit_;
  std::deque<FleetEvent> pending_events_;  // to relay to the other replicas (shared store), bounded likewise
  size_t dropped_audit_ = 0;
  bool writing_ = false;
  bool stop_writer_ = false;
  std::thread writer_;  // last: started in the constructor, after everything it uses
};

}  // namespace pace::server
