#include "pace/server/redis_fleet_store.h"

#include <hiredis/hiredis.h>
#include <spdlog/spdlog.h>
#include <sys/socket.h>
#include <sys/time.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <thread>

#include <cstdio>
#include <cstdlib>
#include <map>
#include <mutex>

#include "note_codec.h"
#include "pace/core/config.h"

namespace pace::server {
namespace {

using Reply = std::unique_ptr<redisReply, void (*)(void*)>;

// KEYS: note, active. ARGV: revision, state, issued, expires, travelled, issued_by, instructions,
// instruction_id, robot_id, active (1/0), odometry mark ("" for none). Applies the revision rule and keeps
// `active` in step.
constexpr const char* kSaveNote = R"lua(
local cur = redis.call('HGET', KEYS[1], 'revision')
if cur and tonumber(cur) > tonumber(ARGV[1]) then return 0 end
redis.call('HSET', KEYS[1], 'revision', ARGV[1], 'state', ARGV[2], 'issued_unix_ns', ARGV[3],
           'expires_unix_ns', ARGV[4], 'travelled_m', ARGV[5], 'issued_by', ARGV[6], 'instructions', ARGV[7],
           'instruction_id', ARGV[8], 'robot_id', ARGV[9], 'odometry_mark_m', ARGV[11])
if ARGV[10] == '1' then redis.call('ZADD', KEYS[2], ARGV[3], KEYS[1]) else redis.call('ZREM', KEYS[2], KEYS[1]) end
return 1
)lua";

// KEYS: estop, estops. ARGV: revision, engaged (1/0), reason, robot_id.
constexpr const char* kSaveEstop = R"lua(
local cur = redis.call('HGET', KEYS[1], 'revision')
if cur and tonumber(cur) > tonumber(ARGV[1]) then return 0 end
redis.call('HSET', KEYS[1], 'revision', ARGV[1], 'engaged', ARGV[2], 'reason', ARGV[3], 'robot_id', ARGV[4])
redis.call('SADD', KEYS[2], ARGV[4])
return 1
)lua";

// KEYS: robot. ARGV: ttl_ms, then the hash's field/value pairs. Replaces the hash and sets its expiry.
constexpr const char* kSavePresence = R"lua(
redis.call('DEL', KEYS[1])
redis.call('HSET', KEYS[1], unpack(ARGV, 3))
redis.call('PEXPIRE', KEYS[1], ARGV[1])
redis.call('SADD', KEYS[2], ARGV[2])
return 1
)lua";

// KEYS: robot. ARGV: replica. Deletes the presence only while that replica holds it.
constexpr const char* kClearPresence = R"lua(
if redis.call('HGET', KEYS[1], 'replica') == ARGV[1] then return redis.call('DEL', KEYS[1]) end
return 0
)lua";

// KEYS: robots. Every robot's presence hash (empty when it has none), in one round trip.
constexpr const char* kLoadPresence = R"lua(
local out = {}
for i, k in ipairs(KEYS) do out[i] = redis.call('HGETALL', k) end
return out
)lua";

std::map<std::string, std::string> Fields(const redisReply* r) {
  std::map<std::string, std::string> out;
  if (r == nullptr || r->type != REDIS_REPLY_ARRAY) return out;
  for (size_t i = 0; i + 1 < r->elements; i += 2) {
    out[std::string(r->element[i]->str, r->element[i]->len)] =
        std::string(r->element[i + 1]->str, r->element[i + 1]->len);
  }
  return out;
}

int64_t Int(const std::map<std::string, std::string>& f, const std::string& k) {
  auto it = f.find(k);
  return it == f.end() ? 0 : std::strtoll(it->second.c_str(), nullptr, 10);
}

std::string Text(const std::map<std::string, std::string>& f, const std::string& k) {
  auto it = f.find(k);
  return it == f.end() ? "" : it->second;
}

double Double(const std::map<std::string, std::string>& f, const std::string& k) {
  auto it = f.find(k);
  return it == f.end() ? 0.0 : std::strtod(it->second.c_str(), nullptr);
}

std::string Real(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

class RedisFleetStore final : public FleetStore {
 public:
  RedisFleetStore(RedisStoreConfig config, HostPort hp) : config_(std::move(config)), hp_(std::move(hp)) {}
  ~RedisFleetStore() override {
    Unsubscribe();
    if (ctx_ != nullptr) redisFree(ctx_);
  }

  Status Ping() { return Command({"PING"}).status(); }

  bool shared() const override { return true; }

  Status SavePresence(const std::vector<std::pair<std::string, RobotPresence>>& present,
                      int ttl_ms) override {
    for (const auto& [robot, p] : present) {
      PACE_RETURN_IF_ERROR(Command({"EVAL",
                                    kSavePresence,
                                    "2",
                                    config_.key_prefix + "robot:" + robot,
                                    config_.key_prefix + "present",
                                    std::to_string(ttl_ms),
                                    robot,
                                    "replica",
                                    p.replica,
                                    "last_seen_unix_ns",
                                    std::to_string(p.last_seen_unix_ns),
                                    "observed",
                                    p.observed ? "1" : "0",
                                    "x",
                                    Real(p.pose.x),
                                    "y",
                                    Real(p.pose.y),
                                    "theta",
                                    Real(p.pose.theta),
                                    "v",
                                    Real(p.velocity.v),
                                    "omega",
                                    Real(p.velocity.omega)})
                               .status());
    }
    return Status::Ok();
  }

  Status ClearPresence(const std::string& robot, const std::string& replica) override {
    return Command({"EVAL", kClearPresence, "1", config_.key_prefix + "robot:" + robot, replica}).status();
  }

  StatusOr<std::map<std::string, RobotPresence>> LoadPresence(
      const std::vector<std::string>& robots) override {
    std::map<std::string, RobotPresence> out;
    if (robots.empty()) return out;
    std::vector<std::string> args = {"EVAL", kLoadPresence, std::to_string(robots.size())};
    for (const std::string& robot : robots) args.push_back(config_.key_prefix + "robot:" + robot);
    PACE_ASSIGN_OR_RETURN(Reply all, Command(args));
    for (size_t i = 0; i < robots.size() && i < all->elements; ++i) {
      const std::string& robot = robots[i];
      const redisReply* r = all->element[i];
      if (r->type != REDIS_REPLY_ARRAY || r->elements == 0) continue;
      const auto f = Fields(r);
      RobotPresence p;
      p.replica = Text(f, "replica");
      p.last_seen_unix_ns = Int(f, "last_seen_unix_ns");
      p.observed = Int(f, "observed") != 0;
      p.pose = {Double(f, "x"), Double(f, "y"), Double(f, "theta")};
      p.velocity = {Double(f, "v"), Double(f, "omega")};
      out[robot] = p;
    }
    return out;
  }

  Status SaveNote(const TrackedNote& n) override {
    const std::string key = NoteKey(n.instruction_id, n.robot_id);
    return Command({"EVAL", kSaveNote, "2", key, config_.key_prefix + "active", std::to_string(n.revision),
                    std::to_string(static_cast<int>(n.state)), std::to_string(n.issued_unix_ns),
                    std::to_string(n.expires_unix_ns), Real(n.travelled_m), n.issued_by,
                    EncodeInstructions(n.instructions), n.instruction_id, n.robot_id,
                    IsActive(n.state) ? "1" : "0", n.odometry_mark_m ? Real(*n.odometry_mark_m) : ""})
        .status();
  }

  StatusOr<std::optional<TrackedNote>> LoadNote(const std::string& id, const std::string& robot) override {
    PACE_ASSIGN_OR_RETURN(Reply r, Command({"HGETALL", NoteKey(id, robot)}));
    if (r->elements == 0) return std::optional<TrackedNote>();
    PACE_ASSIGN_OR_RETURN(TrackedNote n, ParseNote(Fields(r.get())));
    return std::optional<TrackedNote>(std::move(n));
  }

  StatusOr<std::vector<TrackedNote>> LoadActiveNotes() override {
    PACE_ASSIGN_OR_RETURN(Reply keys, Command({"ZRANGE", config_.key_prefix + "active", "0", "-1"}));
    std::vector<TrackedNote> out;
    for (size_t i = 0; i < keys->elements; ++i) {
      PACE_ASSIGN_OR_RETURN(Reply r,
                            Command({"HGETALL", std::string(keys->element[i]->str, keys->element[i]->len)}));
      if (r->elements == 0) continue;
      PACE_ASSIGN_OR_RETURN(TrackedNote n, ParseNote(Fields(r.get())));
      if (IsActive(n.state)) out.push_back(std::move(n));
    }
    return out;
  }

  StatusOr<std::vector<TrackedNote>> LoadActiveNotesOf(const std::string& robot) override {
    PACE_ASSIGN_OR_RETURN(Reply keys, Command({"ZRANGE", config_.key_prefix + "active", "0", "-1"}));
    const std::string mine = config_.key_prefix + "note:" + std::to_string(robot.size()) + ":" + robot + ":";
    std::vector<TrackedNote> out;
    for (size_t i = 0; i < keys->elements; ++i) {
      const std::string key(keys->element[i]->str, keys->element[i]->len);
      if (key.compare(0, mine.size(), mine) != 0) continue;
      PACE_ASSIGN_OR_RETURN(Reply r, Command({"HGETALL", key}));
      if (r->elements == 0) continue;
      PACE_ASSIGN_OR_RETURN(TrackedNote n, ParseNote(Fields(r.get())));
      if (IsActive(n.state)) out.push_back(std::move(n));
    }
    return out;
  }

  StatusOr<std::vector<std::string>> ListPresent() override {
    PACE_ASSIGN_OR_RETURN(Reply r, Command({"SMEMBERS", config_.key_prefix + "present"}));
    std::vector<std::string> out;
    for (size_t i = 0; i < r->elements; ++i) out.emplace_back(r->element[i]->str, r->element[i]->len);
    return out;
  }

  Status Publish(const std::string& channel, const std::string& message) override {
    return Command({"PUBLISH", config_.key_prefix + channel, message}).status();
  }

  Status Subscribe(const std::vector<std::string>& channels, MessageHandler on_message,
                   std::function<void()> on_subscribed) override {
    if (subscriber_.joinable()) return FailedPreconditionError("the fleet store already has a subscription");
    std::vector<std::string> args = {"SUBSCRIBE"};
    for (const std::string& c : channels) args.push_back(config_.key_prefix + c);
    stop_subscriber_.store(false);
    subscriber_ = std::thread(
        [this, args = std::move(args), on_message = std::move(on_message),
         on_subscribed = std::move(on_subscribed)] { SubscriberLoop(args, on_message, on_subscribed); });
    return Status::Ok();
  }

  void Unsubscribe() override {
    stop_subscriber_.store(true);
    {
      std::lock_guard<std::mutex> lock(sub_mu_);
      if (sub_fd_ >= 0) ::shutdown(sub_fd_, SHUT_RDWR);  // wakes the blocking read
    }
    sub_cv_.notify_all();
    if (subscriber_.joinable()) subscriber_.join();
  }

  Status Audit(const AuditEntry& e) override {
    return Command({"XADD", config_.key_prefix + "audit", "*", "stamp_unix_ns",
                    std::to_string(e.stamp_unix_ns), "actor", e.actor, "action", e.action, "instruction_id",
                    e.instruction_id, "robot_id", e.robot_id, "outcome", e.outcome, "detail", e.detail})
        .status();
  }

  StatusOr<std::vector<AuditEntry>> ReadAudit() override {
    PACE_ASSIGN_OR_RETURN(Reply r, Command({"XRANGE", config_.key_prefix + "audit", "-", "+"}));
    std::vector<AuditEntry> out;
    for (size_t i = 0; i < r->elements; ++i) {
      const redisReply* entry = r->element[i];  // [id, [field, value, ...]]
      if (entry->type != REDIS_REPLY_ARRAY || entry->elements != 2) continue;
      const auto f = Fields(entry->element[1]);
      out.push_back({Int(f, "stamp_unix_ns"), Text(f, "actor"), Text(f, "action"), Text(f, "instruction_id"),
                     Text(f, "robot_id"), Text(f, "outcome"), Text(f, "detail")});
    }
    return out;
  }

  Status SaveEstop(const std::string& robot, const EstopRecord& e) override {
    return Command({"EVAL", kSaveEstop, "2", config_.key_prefix + "estop:" + robot,
                    config_.key_prefix + "estops", std::to_string(e.revision), e.engaged ? "1" : "0",
                    e.reason, robot})
        .status();
  }

  StatusOr<std::map<std::string, EstopRecord>> LoadEstops() override {
    PACE_ASSIGN_OR_RETURN(Reply robots, Command({"SMEMBERS", config_.key_prefix + "estops"}));
    std::map<std::string, EstopRecord> out;
    for (size_t i = 0; i < robots->elements; ++i) {
      const std::string robot(robots->element[i]->str, robots->element[i]->len);
      PACE_ASSIGN_OR_RETURN(Reply r, Command({"HGETALL", config_.key_prefix + "estop:" + robot}));
      const auto f = Fields(r.get());
      out[robot] =
          EstopRecord{Int(f, "engaged") != 0, Text(f, "reason"), static_cast<uint64_t>(Int(f, "revision"))};
    }
    return out;
  }

 private:
  std::string NoteKey(const std::string& id, const std::string& robot) const {
    // The robot id's length keeps ("a:b", "c") and ("a", "b:c") apart.
    return config_.key_prefix + "note:" + std::to_string(robot.size()) + ":" + robot + ":" + id;
  }

  static StatusOr<TrackedNote> ParseNote(const std::map<std::string, std::string>& f) {
    TrackedNote n;
    n.instruction_id = Text(f, "instruction_id");
    n.robot_id = Text(f, "robot_id");
    n.issued_by = Text(f, "issued_by");
    PACE_ASSIGN_OR_RETURN(n.instructions, DecodeInstructions(Text(f, "instructions")));
    n.issued_unix_ns = Int(f, "issued_unix_ns");
    n.expires_unix_ns = Int(f, "expires_unix_ns");
    n.travelled_m = std::strtod(Text(f, "travelled_m").c_str(), nullptr);
    n.state = static_cast<NoteState>(Int(f, "state"));
    n.revision = static_cast<uint64_t>(Int(f, "revision"));
    if (const std::string mark = Text(f, "odometry_mark_m"); !mark.empty()) {
      n.odometry_mark_m = std::strtod(mark.c_str(), nullptr);
    }
    return n;
  }

  Status Unavailable(const std::string& why) const {
    return UnavailableError("fleet store redis " + config_.address + ": " + why);
  }

  // One command; a broken connection is replaced and the command sent once more.
  StatusOr<Reply> Command(const std::vector<std::string>& args) {
    std::vector<const char*> argv;
    std::vector<size_t> lens;
    for (const std::string& a : args) {
      argv.push_back(a.data());
      lens.push_back(a.size());
    }
    std::lock_guard<std::mutex> lock(mu_);
    std::string error;
    for (int attempt = 0; attempt < 2; ++attempt) {
      if (ctx_ == nullptr) {
        Status s = ConnectLocked();
        if (!s.ok()) return s;
      }
      auto* raw = static_cast<redisReply*>(
          redisCommandArgv(ctx_, static_cast<int>(argv.size()), argv.data(), lens.data()));
      if (raw == nullptr) {
        error = ctx_->errstr[0] ? ctx_->errstr : "connection lost";
        redisFree(ctx_);
        ctx_ = nullptr;
        continue;
      }
      Reply reply(raw, freeReplyObject);
      if (reply->type == REDIS_REPLY_ERROR) {
        return InternalError("fleet store redis " + config_.address + ": " + args[0] + ": " +
                             std::string(reply->str, reply->len));
      }
      return reply;
    }
    return Unavailable(error);
  }

  // The subscription's own connection (a subscribed Redis connection takes no other commands): subscribe,
  // then read messages until stopped; on any error reconnect after a backoff that doubles from 100 ms to
  // 2 s, and run on_subscribed again once subscribed.
  void SubscriberLoop(const std::vector<std::string>& args, const MessageHandler& on_message,
                      const std::function<void()>& on_subscribed) {
    std::vector<const char*> argv;
    std::vector<size_t> lens;
    for (const std::string& a : args) {
      argv.push_back(a.data());
      lens.push_back(a.size());
    }
    int backoff_ms = 100;
    while (!stop_subscriber_.load()) {
      timeval tv{config_.timeout_ms / 1000, (config_.timeout_ms % 1000) * 1000};
      redisContext* c = redisConnectWithTimeout(hp_.host.c_str(), hp_.port, tv);
      bool subscribed = false;
      if (c != nullptr && c->err == 0) {
        redisEnableKeepAlive(c);
        {
          std::lock_guard<std::mutex> lock(sub_mu_);
          sub_fd_ = c->fd;
        }
        // Confirmations first: one reply per channel.
        if (!stop_subscriber_.load() &&
            redisAppendCommandArgv(c, static_cast<int>(argv.size()), argv.data(), lens.data()) == REDIS_OK) {
          size_t confirmed = 0;
          void* raw = nullptr;
          while (confirmed + 1 < args.size() && redisGetReply(c, &raw) == REDIS_OK) {
            freeReplyObject(raw);
            ++confirmed;
          }
          subscribed = confirmed + 1 == args.size();
        }
        if (subscribed) {
          backoff_ms = 100;
          on_subscribed();
          void* raw = nullptr;
          while (!stop_subscriber_.load() && redisGetReply(c, &raw) == REDIS_OK) {
            Reply reply(static_cast<redisReply*>(raw), freeReplyObject);
            // ["message", channel, payload]
            if (reply->type != REDIS_REPLY_ARRAY || reply->elements != 3) continue;
            const redisReply* kind = reply->element[0];
            if (std::string(kind->str, kind->len) != "message") continue;
            std::string channel(reply->element[1]->str, reply->element[1]->len);
            if (channel.compare(0, config_.key_prefix.size(), config_.key_prefix) == 0)
              channel.erase(0, config_.key_prefix.size());
            on_message(channel, std::string(reply->element[2]->str, reply->element[2]->len));
          }
        }
      }
      {
        std::lock_guard<std::mutex> lock(sub_mu_);
        sub_fd_ = -1;
      }
      if (c != nullptr) redisFree(c);
      if (stop_subscriber_.load()) break;
      if (subscribed) {
        spdlog::warn("fleet store redis {}: subscription lost; reconnecting", config_.address);
      }
      std::unique_lock<std::mutex> lock(sub_mu_);
      sub_cv_.wait_for(lock, std::chrono::milliseconds(backoff_ms), [&] { return stop_subscriber_.load(); });
      backoff_ms = std::min(backoff_ms * 2, 2000);
    }
  }

  Status ConnectLocked() {
    timeval tv{config_.timeout_ms / 1000, (config_.timeout_ms % 1000) * 1000};
    redisContext* c = redisConnectWithTimeout(hp_.host.c_str(), hp_.port, tv);
    if (c == nullptr) return Unavailable("cannot allocate a connection");
    if (c->err) {
      Status s = Unavailable(c->errstr);
      redisFree(c);
      return s;
    }
    redisSetTimeout(c, tv);
    ctx_ = c;
    return Status::Ok();
  }

  const RedisStoreConfig config_;
  const HostPort hp_;
  std::mutex mu_;
  redisContext* ctx_ = nullptr;
  // The subscription (Subscribe): its thread, and the socket Unsubscribe shuts down to wake it.
  std::mutex sub_mu_;
  std::condition_variable sub_cv_;
  int sub_fd_ = -1;
  std::atomic<bool> stop_subscriber_{false};
  std::thread subscriber_;
};

}  // namespace

Status RedisStoreConfig::Validate() const {
  PACE_RETURN_IF_ERROR(ParseHostPort("fleet_redis", address).status());
  if (key_prefix.empty()) return InvalidArgumentError("fleet_redis_prefix is empty");
  return CheckCount("fleet_redis_timeout_ms", timeout_ms, 1, 60000);
}

StatusOr<std::unique_ptr<FleetStore>> OpenRedisFleetStore(const RedisStoreConfig& config) {
  PACE_RETURN_IF_ERROR(config.Validate());
  PACE_ASSIGN_OR_RETURN(HostPort hp, ParseHostPort("fleet_redis", config.address));
  auto store = std::make_unique<RedisFleetStore>(config, hp);
  PACE_RETURN_IF_ERROR(store->Ping().WithPrefix("fleet_redis \"" + config.address + "\""));
  return std::unique_ptr<FleetStore>(std::move(store));
}

}  // namespace pace::server
