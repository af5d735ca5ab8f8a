#include "pace/server/sqlite_fleet_store.h"

#include <sqlite3.h>

#include <mutex>
#include <optional>

#include "note_codec.h"

namespace pace::server {
namespace {

Status SqlError(sqlite3* db, const std::string& what) {
  return InternalError("fleet database: " + what + ": " + sqlite3_errmsg(db));
}

// A prepared statement that finalises itself.
class Stmt {
 public:
  Stmt(sqlite3* db, const char* sql) { rc_ = sqlite3_prepare_v2(db, sql, -1, &s_, nullptr); }
  ~Stmt() { sqlite3_finalize(s_); }
  bool ok() const { return rc_ == SQLITE_OK; }
  sqlite3_stmt* get() { return s_; }
  void Text(int i, const std::string& v) {
    sqlite3_bind_text(s_, i, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT);
  }
  void Blob(int i, const std::string& v) {
    sqlite3_bind_blob(s_, i, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT);
  }
  void Int(int i, int64_t v) { sqlite3_bind_int64(s_, i, v); }
  void Real(int i, double v) { sqlite3_bind_double(s_, i, v); }
  void OptionalReal(int i, const std::optional<double>& v) {
    if (v) {
      sqlite3_bind_double(s_, i, *v);
    } else {
      sqlite3_bind_null(s_, i);
    }
  }
  std::string ColText(int i) {
    const unsigned char* t = sqlite3_column_text(s_, i);
    return t ? std::string(reinterpret_cast<const char*>(t), static_cast<size_t>(sqlite3_column_bytes(s_, i)))
             : "";
  }
  std::string ColBlob(int i) {
    const void* b = sqlite3_column_blob(s_, i);
    return b ? std::string(static_cast<const char*>(b), static_cast<size_t>(sqlite3_column_bytes(s_, i)))
             : "";
  }

 private:
  sqlite3_stmt* s_ = nullptr;
  int rc_ = SQLITE_ERROR;
};

constexpr const char* kNoteColumns =
    "instruction_id, robot_id, issued_by, instructions, issued_unix_ns, expires_unix_ns, travelled_m, state,"
    " revision, odometry_mark_m";

StatusOr<TrackedNote> ReadNote(Stmt& q) {
  TrackedNote n;
  n.instruction_id = q.ColText(0);
  n.robot_id = q.ColText(1);
  n.issued_by = q.ColText(2);
  PACE_ASSIGN_OR_RETURN(std::vector<Instruction> ins, DecodeInstructions(q.ColBlob(3)));
  n.instructions = std::move(ins);
  n.issued_unix_ns = sqlite3_column_int64(q.get(), 4);
  n.expires_unix_ns = sqlite3_column_int64(q.get(), 5);
  n.travelled_m = sqlite3_column_double(q.get(), 6);
  n.state = static_cast<NoteState>(sqlite3_column_int(q.get(), 7));
  n.revision = static_cast<uint64_t>(sqlite3_column_int64(q.get(), 8));
  if (sqlite3_column_type(q.get(), 9) != SQLITE_NULL) n.odometry_mark_m = sqlite3_column_double(q.get(), 9);
  return n;
}

class SqliteFleetStore final : public FleetStore {
 public:
  explicit SqliteFleetStore(sqlite3* db) : db_(db) {}
  ~SqliteFleetStore() override { sqlite3_close(db_); }

  Status Init(int64_t max_bytes);
  Status SaveNote(const TrackedNote& note) override;
  StatusOr<std::optional<TrackedNote>> LoadNote(const std::string& instruction_id,
                                                const std::string& robot_id) override;
  StatusOr<std::vector<TrackedNote>> LoadActiveNotes() override;
  Status Audit(const AuditEntry& entry) override;
  StatusOr<std::vector<AuditEntry>> ReadAudit() override;
  Status SaveEstop(const std::string& robot_id, const EstopRecord& estop) override;
  StatusOr<std::map<std::string, EstopRecord>> LoadEstops() override;

 private:
  Status Exec(const std::string& sql);
  StatusOr<bool> HasColumn(const std::string& table, const std::string& column);
  std::mutex mu_;
  sqlite3* db_;
};

}  // namespace

StatusOr<std::unique_ptr<FleetStore>> OpenSqliteFleetStore(const std::string& path,
                                                           const SqliteStoreOptions& options) {
  sqlite3* db = nullptr;
  if (sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_FULLMUTEX,
                      nullptr) != SQLITE_OK) {
    Status s(StatusCode::kUnavailable,
             "fleet_db_path \"" + path + "\": " + (db ? sqlite3_errmsg(db) : "cannot open"));
    sqlite3_close(db);
    return s;
  }
  auto store = std::make_unique<SqliteFleetStore>(db);
  PACE_RETURN_IF_ERROR(store->Init(options.max_bytes).WithPrefix("fleet_db_path \"" + path + "\""));
  return std::unique_ptr<FleetStore>(std::move(store));
}

namespace {

Status SqliteFleetStore::Init(int64_t max_bytes) {
  sqlite3_busy_timeout(db_, 5000);
  // WAL keeps a writer from blocking readers; synchronous=NORMAL is durable across process crashes in WAL
  // mode (an OS crash may lose the last transactions), enough for a fleet of robots at 5 Hz.
  PACE_RETURN_IF_ERROR(Exec("PRAGMA journal_mode=WAL; PRAGMA synchronous=NORMAL;"));
  PACE_RETURN_IF_ERROR(Exec(
      "CREATE TABLE IF NOT EXISTS notes (instruction_id TEXT NOT NULL, robot_id TEXT NOT NULL, issued_by "
      "TEXT,"
      " instructions BLOB NOT NULL, issued_unix_ns INTEGER, expires_unix_ns INTEGER, travelled_m REAL,"
      " state INTEGER, revision INTEGER NOT NULL DEFAULT 0, odometry_mark_m REAL,"
      " PRIMARY KEY (instruction_id, robot_id));"
      "CREATE TABLE IF NOT EXISTS audit (seq INTEGER PRIMARY KEY AUTOINCREMENT, stamp_unix_ns INTEGER,"
      " actor TEXT, action TEXT, instruction_id TEXT, robot_id TEXT, outcome TEXT, detail TEXT);"
      "CREATE TABLE IF NOT EXISTS estop (robot_id TEXT PRIMARY KEY, engaged INTEGER, reason TEXT,"
      " revision INTEGER NOT NULL DEFAULT 0);"));
  if (max_bytes > 0) {
    int64_t page_size = 0;
    {
      Stmt q(db_, "PRAGMA page_size");
      if (q.ok() && sqlite3_step(q.get()) == SQLITE_ROW) page_size = sqlite3_column_int64(q.get(), 0);
    }
    if (page_size <= 0) return InternalError("cannot read the page size");
    PACE_RETURN_IF_ERROR(Exec("PRAGMA max_page_count = " + std::to_string(max_bytes / page_size) + ";"));
  }
  // Databases from before revisions and odometry marks: add the columns (existing rows get revision 0 and
  // no mark, so they age from the next observation, as before).
  struct Added {
    const char* table;
    const char* column;
    const char* type;
  };
  for (const Added& a : {Added{"notes", "revision", "INTEGER NOT NULL DEFAULT 0"},
                         Added{"estop", "revision", "INTEGER NOT NULL DEFAULT 0"},
                         Added{"notes", "odometry_mark_m", "REAL"}}) {
    PACE_ASSIGN_OR_RETURN(bool has, HasColumn(a.table, a.column));
    if (!has) {
      PACE_RETURN_IF_ERROR(
          Exec(std::string("ALTER TABLE ") + a.table + " ADD COLUMN " + a.column + " " + a.type + ";"));
    }
  }
  return Status::Ok();
}

StatusOr<bool> SqliteFleetStore::HasColumn(const std::string& table, const std::string& column) {
  Stmt q(db_, ("PRAGMA table_info(" + table + ")").c_str());
  if (!q.ok()) return SqlError(db_, "prepare");
  while (sqlite3_step(q.get()) == SQLITE_ROW) {
    if (q.ColText(1) == column) return true;
  }
  return false;
}

Status SqliteFleetStore::Exec(const std::string& sql) {
  char* err = nullptr;
  if (sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &err) != SQLITE_OK) {
    Status s(StatusCode::kInternal, std::string("fleet database: ") + (err ? err : "error"));
    sqlite3_free(err);
    return s;
  }
  return Status::Ok();
}

Status SqliteFleetStore::SaveNote(const TrackedNote& n) {
  std::lock_guard<std::mutex> lock(mu_);
  // Kept only when not older than the stored row: writes made outside the registry lock may arrive in
  // either order (fleet_store.h).
  Stmt q(
      db_,
      "INSERT INTO notes (instruction_id, robot_id, issued_by, instructions, issued_unix_ns,"
      " expires_unix_ns, travelled_m, state, revision, odometry_mark_m) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?)"
      " ON CONFLICT (instruction_id, robot_id) DO UPDATE SET issued_by = excluded.issued_by,"
      " instructions = excluded.instructions, issued_unix_ns = excluded.issued_unix_ns,"
      " expires_unix_ns = excluded.expires_unix_ns, travelled_m = excluded.travelled_m,"
      " state = excluded.state, revision = excluded.revision, odometry_mark_m = excluded.odometry_mark_m"
      " WHERE excluded.revision >= notes.revision");
  if (!q.ok()) return SqlError(db_, "prepare");
  q.Text(1, n.instruction_id);
  q.Text(2, n.robot_id);
  q.Text(3, n.issued_by);
  q.Blob(4, EncodeInstructions(n.instructions));
  q.Int(5, n.issued_unix_ns);
  q.Int(6, n.expires_unix_ns);
  q.Real(7, n.travelled_m);
  q.Int(8, static_cast<int>(n.state));
  q.Int(9, static_cast<int64_t>(n.revision));
  q.OptionalReal(10, n.odometry_mark_m);
  if (sqlite3_step(q.get()) != SQLITE_DONE) return SqlError(db_, "save note");
  return Status::Ok();
}

StatusOr<std::optional<TrackedNote>> SqliteFleetStore::LoadNote(const std::string& id,
                                                                const std::string& robot) {
  std::lock_guard<std::mutex> lock(mu_);
  Stmt q(db_,
         (std::string("SELECT ") + kNoteColumns + " FROM notes WHERE instruction_id = ? AND robot_id = ?")
             .c_str());
  if (!q.ok()) return SqlError(db_, "prepare");
  q.Text(1, id);
  q.Text(2, robot);
  if (sqlite3_step(q.get()) != SQLITE_ROW) return std::optional<TrackedNote>();
  PACE_ASSIGN_OR_RETURN(TrackedNote n, ReadNote(q));
  return std::optional<TrackedNote>(std::move(n));
}

StatusOr<std::vector<TrackedNote>> SqliteFleetStore::LoadActiveNotes() {
  std::lock_guard<std::mutex> lock(mu_);
  Stmt q(db_, (std::string("SELECT ") + kNoteColumns +
               " FROM notes WHERE state IN (1, 2, 3) ORDER BY issued_unix_ns")
                  .c_str());
  if (!q.ok()) return SqlError(db_, "prepare");
  std::vector<TrackedNote> out;
  while (sqlite3_step(q.get()) == SQLITE_ROW) {
    PACE_ASSIGN_OR_RETURN(TrackedNote n, ReadNote(q));
    out.push_back(std::move(n));
  }
  return out;
}

Status SqliteFleetStore::Audit(const AuditEntry& e) {
  std::lock_guard<std::mutex> lock(mu_);
  Stmt q(db_,
         "INSERT INTO audit (stamp_unix_ns, actor, action, instruction_id, robot_id, outcome, detail)"
         " VALUES (?, ?, ?, ?, ?, ?, ?)");
  if (!q.ok()) return SqlError(db_, "prepare");
  q.Int(1, e.stamp_unix_ns);
  q.Text(2, e.actor);
  q.Text(3, e.action);
  q.Text(4, e.instruction_id);
  q.Text(5, e.robot_id);
  q.Text(6, e.outcome);
  q.Text(7, e.detail);
  if (sqlite3_step(q.get()) != SQLITE_DONE) return SqlError(db_, "audit");
  return Status::Ok();
}

StatusOr<std::vector<AuditEntry>> SqliteFleetStore::ReadAudit() {
  std::lock_guard<std::mutex> lock(mu_);
  Stmt q(db_,
         "SELECT stamp_unix_ns, actor, action, instruction_id, robot_id, outcome, detail FROM audit ORDER BY "
         "seq");
  if (!q.ok()) return SqlError(db_, "prepare");
  std::vector<AuditEntry> out;
  while (sqlite3_step(q.get()) == SQLITE_ROW) {
    AuditEntry e;
    e.stamp_unix_ns = sqlite3_column_int64(q.get(), 0);
    e.actor = q.ColText(1);
    e.action = q.ColText(2);
    e.instruction_id = q.ColText(3);
    e.robot_id = q.ColText(4);
    e.outcome = q.ColText(5);
    e.detail = q.ColText(6);
    out.push_back(std::move(e));
  }
  return out;
}

Status SqliteFleetStore::SaveEstop(const std::string& robot_id, const EstopRecord& estop) {
  std::lock_guard<std::mutex> lock(mu_);
  Stmt q(db_,
         "INSERT INTO estop (robot_id, engaged, reason, revision) VALUES (?, ?, ?, ?)"
         " ON CONFLICT (robot_id) DO UPDATE SET engaged = excluded.engaged, reason = excluded.reason,"
         " revision = excluded.revision WHERE excluded.revision >= estop.revision");
  if (!q.ok()) return SqlError(db_, "prepare");
  q.Text(1, robot_id);
  q.Int(2, estop.engaged ? 1 : 0);
  q.Text(3, estop.reason);
  q.Int(4, static_cast<int64_t>(estop.revision));
  if (sqlite3_step(q.get()) != SQLITE_DONE) return SqlError(db_, "save estop");
  return Status::Ok();
}

StatusOr<std::map<std::string, EstopRecord>> SqliteFleetStore::LoadEstops() {
  std::lock_guard<std::mutex> lock(mu_);
  Stmt q(db_, "SELECT robot_id, engaged, reason, revision FROM estop");
  if (!q.ok()) return SqlError(db_, "prepare");
  std::map<std::string, EstopRecord> out;
  while (sqlite3_step(q.get()) == SQLITE_ROW) {
    out[q.ColText(0)] = EstopRecord{sqlite3_column_int(q.get(), 1) != 0, q.ColText(2),
                                    static_cast<uint64_t>(sqlite3_column_int64(q.get(), 3))};
  }
  return out;
}

}  // namespace
}  // namespace pace::server
