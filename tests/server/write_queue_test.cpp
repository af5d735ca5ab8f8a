// The streams' outgoing queue (pace/server/write_queue.h) without gRPC: one write in flight, coalescing,
// priority, capacity, finishing after the write in flight. Messages are strings, the finish status an int.
#include "pace/server/write_queue.h"

#include <gtest/gtest.h>

#include <string>

namespace pace::server {
namespace {

using Queue = WriteQueue<std::string, int>;

TEST(FleetWriteQueueTest, OneWriteInFlightAndTheRestInOrder) {
  Queue q(Queue::Options{});
  const std::string* first = q.Push("a");
  ASSERT_NE(first, nullptr);  // nothing in flight: write it now
  EXPECT_EQ(*first, "a");
  EXPECT_EQ(q.Push("b"), nullptr);  // waits for "a"
  EXPECT_EQ(q.Push("c"), nullptr);
  Queue::Done d = q.WriteDone(true, -1);
  ASSERT_NE(d.next, nullptr);
  EXPECT_EQ(*d.next, "b");
  d = q.WriteDone(true, -1);
  ASSERT_NE(d.next, nullptr);
  EXPECT_EQ(*d.next, "c");
  d = q.WriteDone(true, -1);
  EXPECT_EQ(d.next, nullptr);  // empty: the next Push writes at once
  EXPECT_FALSE(d.finish);
  ASSERT_NE(q.Push("d"), nullptr);
}

TEST(FleetWriteQueueTest, ANewerMessageWithTheSameKeyReplacesTheWaitingOneAndPriorityGoesFirst) {
  Queue q(Queue::Options{});
  ASSERT_NE(q.Push("forecast-1", /*coalesce=*/1), nullptr);  // in flight: never replaced
  EXPECT_EQ(q.Push("list-1", 2), nullptr);
  EXPECT_EQ(q.Push("forecast-2", 1), nullptr);
  EXPECT_EQ(q.Push("list-2", 2), nullptr);      // replaces list-1 in its place
  EXPECT_EQ(q.Push("forecast-3", 1), nullptr);  // replaces forecast-2
  EXPECT_EQ(q.Push("stop", 0, /*priority=*/true), nullptr);
  // Waiting: stop, list-2, forecast-3.
  std::vector<std::string> order;
  for (Queue::Done d = q.WriteDone(true, -1); d.next; d = q.WriteDone(true, -1)) order.push_back(*d.next);
  EXPECT_EQ(order, (std::vector<std::string>{"stop", "list-2", "forecast-3"}));
}

TEST(FleetWriteQueueTest, TagsComeBackOnceWrittenNotWhenTheWriteFailed) {
  Queue q(Queue::Options{});
  ASSERT_NE(q.Push("list", 2, false, {"n-1", "n-2"}), nullptr);
  EXPECT_EQ(q.Push("list-again", 2, false, {"n-3"}), nullptr);
  Queue::Done d = q.WriteDone(true, -1);
  EXPECT_EQ(d.written_tag, (std::vector<std::string>{"n-1", "n-2"}));
  ASSERT_NE(d.next, nullptr);
  d = q.WriteDone(false, /*on_failure=*/14);  // the robot went away: not delivered
  EXPECT_TRUE(d.written_tag.empty());
  ASSERT_TRUE(d.finish);
  EXPECT_EQ(*d.finish, 14);
}

TEST(FleetWriteQueueTest, FinishWaitsForTheWriteInFlightAndTheFirstRequestWins) {
  Queue q(Queue::Options{});
  ASSERT_NE(q.Push("a"), nullptr);
  EXPECT_EQ(q.Push("b"), nullptr);
  EXPECT_FALSE(q.RequestFinish(10));  // "a" is in flight: WriteDone finishes
  EXPECT_FALSE(q.RequestFinish(11));  // the first request wins
  EXPECT_TRUE(q.finish_requested());
  EXPECT_EQ(q.Push("c"), nullptr);  // refused once finishing
  Queue::Done d = q.WriteDone(true, -1);
  EXPECT_EQ(d.next, nullptr);  // "b" is dropped
  ASSERT_TRUE(d.finish);
  EXPECT_EQ(*d.finish, 10);

  Queue idle(Queue::Options{});
  std::optional<int> now = idle.RequestFinish(0);  // nothing in flight: finish now
  ASSERT_TRUE(now);
  EXPECT_EQ(*now, 0);
}

TEST(FleetWriteQueueTest, AFullQueueDropsTheOldestWaitingMessage) {
  Queue q(Queue::Options{2});
  ASSERT_NE(q.Push("e0"), nullptr);  // in flight, not counted
  q.Push("e1");
  q.Push("e2");
  q.Push("e3");  // full (e1, e2): e1 goes
  EXPECT_EQ(q.counts().dropped, 1u);
  std::vector<std::string> order;
  for (Queue::Done d = q.WriteDone(true, -1); d.next; d = q.WriteDone(true, -1)) order.push_back(*d.next);
  EXPECT_EQ(order, (std::vector<std::string>{"e2", "e3"}));
}

TEST(FleetWriteQueueTest, AFullRefusingQueueKeepsWhatWaitsAndCountsTheRefusal) {
  Queue q(Queue::Options{2, Queue::WhenFull::kRefuse});
  ASSERT_NE(q.Push("e0"), nullptr);  // in flight, not counted
  EXPECT_TRUE(q.write_started().has_value());
  q.Push("e1");
  q.Push("e2");
  EXPECT_EQ(q.Push("e3"), nullptr);  // full (e1, e2): e3 is refused, e1 stays
  EXPECT_EQ(q.counts().refused, 1u);
  EXPECT_EQ(q.counts().dropped, 0u);
  EXPECT_EQ(q.counts().waiting, 2u);
  EXPECT_EQ(q.Push("e1-newer", 0), nullptr);  // still full
  EXPECT_EQ(q.counts().refused, 2u);
  std::vector<std::string> order;
  for (Queue::Done d = q.WriteDone(true, -1); d.next; d = q.WriteDone(true, -1)) order.push_back(*d.next);
  EXPECT_EQ(order, (std::vector<std::string>{"e1", "e2"}));
  EXPECT_FALSE(q.write_started().has_value());
}

}  // namespace
}  // namespace pace::server
