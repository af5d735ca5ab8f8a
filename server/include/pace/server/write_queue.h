// pace/server/write_queue.h — the outgoing queue of one server stream (a robot's Fleet.Connect, a
// supervisor's Fleet.WatchFleet), without gRPC.
//
// A gRPC stream allows one write in flight, so messages wait here, and a reactor asks the queue what to
// write next and when to finish. The rules: a message with a coalescing key replaces a waiting one with
// the same key (a newer forecast or instruction list supersedes the older: the robot wants the latest,
// not a backlog); a priority message goes ahead of everything waiting (an emergency stop); with a capacity,
// a full queue either drops its oldest waiting message (kDropOldest: a watcher that far behind loses the
// oldest events) or refuses the new one and says so (kRefuse: the caller ends a stream whose peer does not
// read, rather than lose a message it must deliver).
// Finishing waits for the write in flight; what is still waiting then is dropped.
//
//   WriteQueue<v1::FleetEvent, grpc::Status> q(WriteQueue<v1::FleetEvent, grpc::Status>::Options{1024});
//   if (const v1::FleetEvent* m = q.Push(event)) StartWrite(m);     // in a reactor
//   WriteQueue<...>::Done d = q.WriteDone(ok, failure_status);      // in OnWriteDone
//   if (d.next) StartWrite(d.next);
//   if (d.finish) Finish(*d.finish);
//
// Threading: thread-safe (one internal mutex). The pointers returned stay valid until the next WriteDone.
#pragma once

#include <chrono>
#include <cstddef>
#include <deque>
#include <mutex>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace pace::server {

template <typename Msg, typename FinishStatus>
class WriteQueue {
 public:
  enum class WhenFull { kDropOldest, kRefuse };
  struct Options {
    size_t capacity = 0;  // most messages waiting; 0 = no limit
    WhenFull when_full = WhenFull::kDropOldest;
  };
  struct Done {
    const Msg* next = nullptr;             // start this write now
    std::optional<FinishStatus> finish;    // finish the stream now with this
    std::vector<std::string> written_tag;  // the tag of the message just written (empty if it failed)
  };

  explicit WriteQueue(Options options) : options_(options) {}

  // Queues `msg`; returns it when the caller must start writing it now. `coalesce` != 0 replaces a waiting
  // message with the same key; `tag` comes back in Done::written_tag once the message was written. A
  // message refused by a full kRefuse queue is dropped and counted in counts().refused.
  const Msg* Push(Msg msg, int coalesce = 0, bool priority = false, std::vector<std::string> tag = {}) {
    std::lock_guard<std::mutex> lock(mu_);
    if (finish_requested_) return nullptr;
    Item item{std::move(msg), coalesce, std::move(tag)};
    if (coalesce != 0) {
      for (Item& w : waiting_) {
        if (w.coalesce == coalesce) {
          w = std::move(item);
          return nullptr;  // a write is in flight, or the replaced message would have been started
        }
      }
    }
    if (options_.capacity > 0 && waiting_.size() >= options_.capacity) {
      if (options_.when_full == WhenFull::kRefuse) {
        ++refused_;
        return nullptr;
      }
      waiting_.pop_front();
      ++dropped_;
    }
    if (priority) {
      waiting_.push_front(std::move(item));
    } else {
      waiting_.push_back(std::move(item));
    }
    return writing_ ? nullptr : TakeNextLocked();
  }

  // Asks to finish with `status` (the first request wins). Returns the status when the caller must call
  // Finish now; otherwise WriteDone returns it once the write in flight completes.
  std::optional<FinishStatus> RequestFinish(FinishStatus status) {
    std::lock_guard<std::mutex> lock(mu_);
    if (finish_requested_) return std::nullopt;
    finish_requested_ = true;
    status_ = std::move(status);
    if (writing_) return std::nullopt;
    finished_ = true;
    return status_;
  }

  // The write in flight completed (`ok`: it was written). A failed write finishes with `on_failure`
  // unless a finish was already requested.
  Done WriteDone(bool ok, FinishStatus on_failure) {
    std::lock_guard<std::mutex> lock(mu_);
    Done d;
    writing_ = false;
    if (ok) d.written_tag = std::move(current_.tag);
    if (!ok && !finish_requested_) {
      finish_requested_ = true;
      status_ = std::move(on_failure);
    }
    if (!finish_requested_ && !waiting_.empty()) {
      d.next = TakeNextLocked();
    } else if (finish_requested_ && !finished_) {
      finished_ = true;
      d.finish = status_;
    }
    return d;
  }

  bool finish_requested() const {
    std::lock_guard<std::mutex> lock(mu_);
    return finish_requested_;
  }
  struct Counts {
    size_t waiting = 0;  // messages waiting now (the one in flight not counted)
    size_t dropped = 0;  // oldest messages dropped by a full kDropOldest queue
    size_t refused = 0;  // new messages refused by a full kRefuse queue
  };
  Counts counts() const {
    std::lock_guard<std::mutex> lock(mu_);
    return Counts{waiting_.size(), dropped_, refused_};
  }
  // When the write in flight was handed out (steady clock); nullopt when none is in flight.
  std::optional<std::chrono::steady_clock::time_point> write_started() const {
    std::lock_guard<std::mutex> lock(mu_);
    if (!writing_) return std::nullopt;
    return write_started_;
  }

 private:
  struct Item {
    Msg msg;
    int coalesce = 0;
    std::vector<std::string> tag;
  };
  const Msg* TakeNextLocked() {
    current_ = std::move(waiting_.front());
    waiting_.pop_front();
    writing_ = true;
    write_started_ = std::chrono::steady_clock::now();
    return &current_.msg;
  }

  const Options options_;
  mutable std::mutex mu_;
  std::deque<Item> waiting_;
  Item current_;
  bool writing_ = false;
  std::chrono::steady_clock::time_point write_started_{};
  bool finish_requested_ = false;
  bool finished_ = false;
  FinishStatus status_{};
  size_t dropped_ = 0;
  size_t refused_ = 0;
};

}  // namespace pace::server
