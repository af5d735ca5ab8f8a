// pace/server/fleet_core.h — the fleet's state without a transport: the registry of robots and the ledger
// of their instructions (server/README.md, "Fleet").
//
// FleetCore knows which robots exist, which are connected (through a RobotLink that the transport
// implements), their telemetry, their notes and their emergency stops. Each method changes that state under
// one mutex and returns what must follow as FleetEffects — notes and stops to store, audit rows, events for
// watchers, calls on robot links — without doing any of it: the caller (FleetHub) does them after the lock
// is released, and a test reads them. Every change of a note's state goes through one function, StepNote.
//
//   FleetCore core(options, auth.robot_ids());
//   StatusOr<FleetEffects> fx = core.Attach("rover-1", link, UnixNowNs());
//   if (fx.ok()) hub.Run(*std::move(fx));            // store, then watchers, then links
//
// Threading: every method is thread-safe and calls nothing outside the core (no store, no link, no
// callback), so it may be called from any thread, including a gRPC reaction.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "pace/core/instruction.h"
#include "pace/core/pose.h"
#include "pace/core/status.h"
#include "pace/server/fleet_instructions.h"
#include "pace/server/fleet_store.h"

namespace pace::server {

// Same values as pace.v1.FleetEventType.
enum class FleetEventType : int {
  kConnected = 1,
  kDisconnected = 2,
  kInstructionDelivered = 3,
  kInstructionAcknowledged = 4,
  kInstructionExpired = 5,
  kInstructionRetired = 6,
  kForecastLatencyAlert = 7,
  kEmergencyStop = 8,
};

struct FleetEvent {
  FleetEventType type = FleetEventType::kConnected;
  std::string robot_id;
  std::string instruction_id;  // for instruction events
  int64_t stamp_unix_ns = 0;
  std::string message;
  double latency_ms = 0.0;  // for latency alerts
};

// One instruction of an active note as it stands now (a robot's instruction list, ListRobots).
struct ActiveInstruction {
  std::string instruction_id;
  Instruction instruction;   // distance_m and bin recomputed for the remaining distance
  double remaining_m = 0.0;  // negative once passed
  int64_t expires_unix_ns = 0;
  NoteState state = NoteState::kAccepted;
};

// A robot's live connection, implemented by the transport (the gRPC stream in fleet_service.cpp). The core
// keeps links and names them in FleetEffects; only FleetHub::Run calls them, outside the registry lock.
class RobotLink {
 public:
  virtual ~RobotLink() = default;
  virtual void SendWelcome() = 0;
  // The robot's complete instruction list; `note_ids` are the notes it carries (delivered once written).
  virtual void SendInstructions(const std::vector<ActiveInstruction>& list,
                                std::vector<std::string> note_ids) = 0;
  virtual void SendEmergencyStop(const EstopRecord& estop) = 0;  // ahead of anything waiting
  virtual void Close(StatusCode code, const std::string& why) = 0;
  // Called by the hub's clock (every expiry period) on every attached link, with no fleet lock held: a
  // transport checks its own health here (pace-server drops a robot that has stopped reading its stream).
  virtual void Tick() {}
};

struct LinkCall {
  enum class Kind { kWelcome, kInstructions, kEmergencyStop, kClose };
  Kind kind = Kind::kWelcome;
  std::shared_ptr<RobotLink> link;
  std::vector<ActiveInstruction> instructions;  // kInstructions
  std::vector<std::string> note_ids;            // kInstructions
  EstopRecord estop;                            // kEmergencyStop
  Status close;                                 // kClose: code and reason
};

// What a transition leaves to do, in the order it happened within each list.
struct FleetEffects {
  std::vector<TrackedNote> notes;                           // SaveNote
  std::vector<std::pair<std::string, EstopRecord>> estops;  // SaveEstop (robot id, stop)
  std::vector<AuditEntry> audit;                            // Audit
  std::vector<FleetEvent> events;                           // to every watcher
  std::vector<LinkCall> calls;                              // on robot links
  std::vector<std::shared_ptr<const void>> released;        // references dropped after the lock
  // `notes` holds a note's first odometry mark: they are stored before the robot is told anything more,
  // since a replica that takes the robot over after a crash can age a note only from a stored mark.
  bool store_before_calls = false;

  void Append(FleetEffects&& other);
  bool empty() const;
};

// What happens to a note.
struct NoteInput {
  enum class Kind {
    kAccept,   // stored: SendInstruction accepted it (audit "send")
    kDeliver,  // the update carrying it was written to the robot's stream
    kAck,      // the robot acknowledged it
    kTravel,   // the robot drove `travel_m` since its previous observation
    kExpire,   // the clock reached `now_unix_ns`
  };
  Kind kind = Kind::kDeliver;
  int64_t now_unix_ns = 0;
  double travel_m = 0.0;  // kTravel
  std::string detail;     // kAccept: what was sent, for the audit log
};

// The one transition of the instruction life cycle (fleet_instructions.h): applies `input` to `note` and
// appends what follows to `fx` — the note to store (revision bumped) when its state, passed instructions
// or bins changed, the audit row, the watchers' event. Returns true when the robot needs a new
// instruction list. An input that does not apply (an ack for a note already acknowledged, travel on a
// retired note) changes nothing and returns false.
//
//   state       kAccept  kDeliver            kAck                 kTravel              kExpire
//   ACCEPTED    push     -> DELIVERED        -> ACKNOWLEDGED      bins/RETIRED, push   -> EXPIRED, push
//   DELIVERED   -        -                   -> ACKNOWLEDGED      bins/RETIRED, push   -> EXPIRED, push
//   ACKNOWLEDGED -       -                   -                    bins/RETIRED, push   -> EXPIRED, push
bool StepNote(TrackedNote* note, const NoteInput& input, FleetEffects* fx);

// "DELIVERY_STATE_ACCEPTED", ...: the audit log's outcome names (pace.v1.DeliveryState's).
const char* NoteStateName(NoteState state);

struct FleetCoreOptions {
  bool closed_membership = false;      // true (an auth file names the robots): others may not connect
  int max_active_notes_per_robot = 8;  // more pending notes for one robot are rejected
  double latency_alert_ms = 250.0;     // a slower forecast raises kForecastLatencyAlert
};

// A robot's reported state with each accepted observation.
struct RobotTelemetry {
  Pose2D pose;              // odometry frame
  Twist2D velocity;         // robot frame
  double odometry_m = 0.0;  // cumulative, as the robot reports it
};

// A robot as the supervisor sees it.
struct RobotSnapshot {
  std::string robot_id;
  bool connected = false;
  int64_t last_seen_unix_ns = 0;  // 0 = never
  bool observed = false;          // an observation was accepted (pose and velocity are from it)
  Pose2D pose;
  Twist2D velocity;
  std::vector<ActiveInstruction> instructions;
  int64_t last_forecast_unix_ns = 0;  // 0 = none yet
  double forecast_latency_ms = -1.0;  // of the latest forecast; negative = none yet
  Pose2D forecast_pose;               // of the observation the latest forecast answers
  bool emergency_stopped = false;
};

// A note SendInstruction wants stored for one robot (FleetCore::Reserve), or why not.
struct NoteResult {
  std::string robot_id;
  NoteState state = NoteState::kAccepted;  // kAccepted (reserved), kRejected, kUnknownRobot, or the state
                                           // of an earlier note with the same id
  std::string message;                     // why, when not reserved
  std::optional<TrackedNote> reserved;     // to store, then Commit
};

class FleetCore {
 public:
  FleetCore(FleetCoreOptions options, const std::vector<std::string>& configured_robots);
  FleetCore(const FleetCore&) = delete;
  FleetCore& operator=(const FleetCore&) = delete;

  const FleetCoreOptions& options() const { return options_; }

  // Resumes what a store kept: active notes (issue order) and latched stops. Returns the notes resumed.
  size_t Restore(std::vector<TrackedNote> active_notes, const std::map<std::string, EstopRecord>& estops);

  // --- Robot streams.
  // PERMISSION_DENIED for a robot that is not configured (closed membership). A link already attached for
  // the robot is closed (ABORTED): the newest connection wins.
  StatusOr<FleetEffects> Attach(const std::string& robot_id, std::shared_ptr<RobotLink> link, int64_t now);
  // Nothing when `link` is no longer the robot's (it was superseded). `why` ends the disconnect event's
  // message ("disconnected: why"); empty = the robot went away.
  FleetEffects Detach(const std::string& robot_id, const RobotLink* link, const std::string& why = "");
  // An accepted observation. `*supervisor` receives the robot's current supervisor instructions (issue
  // order) for the forecaster.
  FleetEffects Observe(const std::string& robot_id, const RobotTelemetry& telemetry, int64_t now,
                       std::vector<Instruction>* supervisor);
  FleetEffects Delivered(const std::string& robot_id, const std::vector<std::string>& note_ids, int64_t now);
  FleetEffects Acknowledged(const std::string& robot_id, const std::string& note_id, int64_t now);
  FleetEffects RecordForecast(const std::string& robot_id, double latency_ms, const Pose2D& observation_pose,
                              int64_t now);
  FleetEffects Expire(int64_t now);  // every note whose ttl ran out
  FleetEffects CloseAll(StatusCode code, const std::string& why);
  // Every attached link (for the hub's clock).
  std::vector<std::shared_ptr<RobotLink>> Links() const;

  // --- Supervisor.
  // The robots addressed: every known robot, or `ids` without repeats (unknown ones included).
  std::vector<std::string> Targets(bool all, const std::vector<std::string>& ids) const;
  // SendInstruction in two halves around the store write. Reserve, per target: UNKNOWN_ROBOT, the state of
  // a note with this id the robot already has (`stored` holds those the store knows), REJECTED when the
  // robot has too many pending, else a reserved note that counts as pending but reaches no one until
  // Commit. `fx` gets the audit rows of the refusals. `ledger_active` (replicas sharing a store): per robot,
  // the ids of its active notes in the shared ledger; the pending limit counts them with this core's own
  // (each id once), so notes sent through other replicas count too.
  std::vector<NoteResult> Reserve(
      const std::string& instruction_id, const std::vector<std::string>& targets,
      const std::vector<Instruction>& instructions, int64_t now, int64_t ttl_ns,
      const std::map<std::string, NoteState>& stored, const std::string& what, FleetEffects* fx,
      const std::map<std::string, std::vector<std::string>>* ledger_active = nullptr);
  // Whether a stream of the robot is attached here.
  bool HoldsStream(const std::string& robot_id) const;
  // After the store write: `stored` ok makes the note accepted (audit, push to the robot); an error drops
  // the reservation.
  FleetEffects Commit(const std::string& instruction_id, const std::string& robot_id, const Status& stored,
                      const std::string& what, int64_t now);
  // Sets the stop of each known target; `*stopped` gets the robots whose state was set. The revision is
  // max(previous + 1, now in microseconds), so stops set by different replicas order by time in a shared
  // store.
  FleetEffects EmergencyStop(bool engage, const std::string& reason, const std::vector<std::string>& targets,
                             int64_t now, std::vector<std::string>* stopped);

  std::vector<RobotSnapshot> List() const;
  std::optional<RobotSnapshot> Find(const std::string& robot_id) const;

  // --- Replicas sharing a store (server/README.md, "Several replicas"): a replica keeps the notes of the
  // robots whose stream it holds; the ledger keeps the rest.
  // Takes what the store holds for a robot: each active note this core lacks, or holds at a lower
  // revision, and the stop when its revision is higher. Pushes the robot its list and the stop when they
  // changed and it is attached here (no events: the replica that made the change made them). Nothing for a
  // robot this core does not know.
  FleetEffects Adopt(const std::string& robot_id, std::vector<TrackedNote> notes,
                     const std::optional<EstopRecord>& estop);
  // Closes the robot's stream here (ABORTED, `why`), when one is attached: a newer connection of the robot
  // is held by another replica. The stream's end detaches it.
  FleetEffects Supersede(const std::string& robot_id, const std::string& why);
  // Makes a robot another replica holds known here (a no-op for one not configured under closed
  // membership), so that notes and stops can address it.
  void Learn(const std::string& robot_id);
  // Forgets the robot's committed notes when no stream of it is attached here; returns whether it did.
  bool ReleaseIfDetached(const std::string& robot_id);

 private:
  struct Note {
    TrackedNote note;
    bool committed = false;  // stored and accepted; a reservation reaches no robot
  };
  struct Robot {
    bool configured = false;
    std::shared_ptr<RobotLink> link;
    int64_t last_seen_ns = 0;
    bool observed = false;
    Pose2D pose;
    Twist2D velocity;
    std::optional<double> odometry_m;
    int64_t last_forecast_ns = 0;
    double last_latency_ms = -1.0;
    Pose2D last_forecast_pose;
    EstopRecord estop;
    std::vector<Note> notes;  // active (and reserved), in issue order
  };

  Robot* FindLocked(const std::string& robot_id);
  std::vector<ActiveInstruction> ActiveLocked(const Robot& r) const;
  void PushLocked(Robot& r, FleetEffects* fx) const;
  RobotSnapshot SnapshotLocked(const std::string& id, const Robot& r) const;

  const FleetCoreOptions options_;
  mutable std::mutex mu_;
  std::map<std::string, Robot> robots_;
};

}  // namespace pace::server
