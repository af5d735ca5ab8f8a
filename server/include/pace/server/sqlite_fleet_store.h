// pace/server/sqlite_fleet_store.h — the Fleet service's store in an embedded SQLite file: the default,
// for one pace-server process (pace/server/fleet_store.h has the interface and its rules).
//
// Tables: notes (one row per instruction id and robot: the instructions as issued, issue and expiry times,
// distance travelled since issue, delivery state, revision), audit (append-only: when, who, action,
// instruction id, robot, outcome, detail) and estop (latched emergency stops, revision). ":memory:" keeps
// everything in memory (nothing survives a restart). Durability: WAL with synchronous=NORMAL, so a write
// that returned survives a crash of the process; a crash of the machine may lose the last transactions.
// A database written before notes and stops had revisions is upgraded in place (revision 0).
//
// With max_bytes the database cannot grow past that size (SQLite's max_page_count): a write that would
// fails as on a full disk ("database or disk is full"), so a runaway audit log cannot fill the machine.
//
//   StatusOr<std::unique_ptr<FleetStore>> store = OpenSqliteFleetStore("pace-fleet.db");
//
// Threading: all methods are serialised by an internal mutex.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "pace/core/status.h"
#include "pace/server/fleet_store.h"

namespace pace::server {

struct SqliteStoreOptions {
  int64_t max_bytes = 0;  // 0 = no limit; else the database's largest size (rounded down to whole pages)
};

// UNAVAILABLE naming fleet_db_path when the file cannot be opened.
StatusOr<std::unique_ptr<FleetStore>> OpenSqliteFleetStore(const std::string& path,
                                                           const SqliteStoreOptions& options = {});

}  // namespace pace::server
