// pace/server/redis_fleet_store.h — the Fleet service's store in a Redis server (Debian's redis-server 7,
// client libhiredis): the ledger of notes, the audit log and the emergency stops outside the process, for
// a pace-server whose state must survive the loss of its machine, and the base for several replicas
// (server/README.md, "Several replicas": what is done and what is not).
//
// Keys (every one starts with `key_prefix`, so fleets can share a Redis):
//   note:<len(robot)>:<robot>:<id>  hash: the note's fields, `instructions` as in note_codec (bytes)
//   active                          sorted set of the active notes' keys, scored by issue time
//   audit                           stream: one entry per audit row (XADD; XRANGE reads it in order)
//   estop:<robot>, estops           hash per latched stop; set of the robots that have one
//   robot:<robot>                   hash: which replica holds the robot's stream (RobotPresence), expiring
// The revision rule of fleet_store.h is applied inside Redis (a Lua script per write), so writes from
// several threads or processes keep the newest state. A note write and its `active` entry change together.
//
// Durability: what a write that returned keeps depends on the Redis server's configuration, not on this
// client. With `appendonly yes` and `appendfsync everysec` (deploy/README.md) a crash of the Redis process
// loses nothing acknowledged, a crash of its machine up to about one second (two when the disk stalls);
// `appendfsync always` loses nothing at a cost per write; without the append-only file everything since
// the last snapshot is lost.
//
// Failures: each call has `timeout_ms` to connect and answer; a broken connection is replaced and the
// command sent once more (the writes are idempotent, except that an audit row may then be written twice),
// then UNAVAILABLE naming the address. FleetHub's policy decides what a failure means (fleet_hub.h).
//
//   RedisStoreConfig rc;
//   rc.address = "127.0.0.1:6379";
//   StatusOr<std::unique_ptr<FleetStore>> store = OpenRedisFleetStore(rc);
//
// Threading: thread-safe; one connection, commands serialised by a mutex.
#pragma once

#include <memory>
#include <string>

#include "pace/core/status.h"
#include "pace/server/fleet_store.h"

namespace pace::server {

struct RedisStoreConfig {
  std::string address;               // HOST:PORT of the Redis server
  std::string key_prefix = "pace:";  // every key starts with this
  int timeout_ms = 1000;             // to connect, and for each command's answer
  Status Validate() const;           // names fleet_redis / fleet_redis_prefix
};

// Connects and checks the server answers (PING); UNAVAILABLE naming fleet_redis when it does not.
StatusOr<std::unique_ptr<FleetStore>> OpenRedisFleetStore(const RedisStoreConfig& config);

}  // namespace pace::server
