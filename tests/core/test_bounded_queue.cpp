// BoundedQueue<T> (core/bounded_queue.h): order, the two overflow policies, obsolete-item removal,
// waitIdle() over items in progress, and close() waking every waiter.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>
#include <vector>

#include "msvio/core/bounded_queue.h"

namespace msvio {
namespace {

using namespace std::chrono_literals;

TEST(BoundedQueue, FifoAcrossThreads) {
  BoundedQueue<int> q(8);
  std::vector<int> got;
  std::thread consumer([&] {
    while (auto v = q.pop()) {
      got.push_back(*v);
      q.done();
      if (*v == 999) break;
    }
  });
  for (int i = 0; i < 1000; ++i) EXPECT_TRUE(q.push(i).empty());  // kBlock never removes
  consumer.join();
  ASSERT_EQ(got.size(), 1000u);
  for (int i = 0; i < 1000; ++i) EXPECT_EQ(got[static_cast<size_t>(i)], i);
}

TEST(BoundedQueue, BlockingPushWaitsForRoom) {
  BoundedQueue<int> q(2);
  q.push(1);
  q.push(2);
  std::atomic<bool> pushed{false};
  std::thread producer([&] {
    q.push(3);
    pushed = true;
  });
  std::this_thread::sleep_for(50ms);
  EXPECT_FALSE(pushed.load());  // full: the third push waits
  EXPECT_EQ(*q.pop(), 1);
  producer.join();
  EXPECT_TRUE(pushed.load());
  EXPECT_EQ(q.size(), 2u);
}

TEST(BoundedQueue, DropOldestReturnsWhatItDropped) {
  BoundedQueue<int> q(2, QueueOverflow::kDropOldest);
  EXPECT_TRUE(q.push(1).empty());
  EXPECT_TRUE(q.push(2).empty());
  const std::vector<int> dropped = q.push(3);
  ASSERT_EQ(dropped.size(), 1u);
  EXPECT_EQ(dropped[0], 1);
  EXPECT_EQ(*q.pop(), 2);
  EXPECT_EQ(*q.pop(), 3);
}

TEST(BoundedQueue, ObsoleteItemsAreRemovedInOrder) {
  BoundedQueue<int> q(10);
  for (int v : {1, 2, 3, 4}) q.push(v);
  const std::vector<int> removed = q.push(5, [](int v) { return v % 2 == 0; });
  EXPECT_EQ(removed, (std::vector<int>{2, 4}));
  EXPECT_EQ(*q.pop(), 1);
  EXPECT_EQ(*q.pop(), 3);
  EXPECT_EQ(*q.pop(), 5);
}

TEST(BoundedQueue, WaitIdleCoversTheItemInProgress) {
  BoundedQueue<int> q(4);
  std::atomic<bool> finished{false};
  q.push(1);
  std::thread consumer([&] {
    EXPECT_TRUE(q.pop().has_value());
    std::this_thread::sleep_for(50ms);  // the queue is empty, the item still in progress
    finished = true;
    q.done();
  });
  q.waitIdle();
  EXPECT_TRUE(finished.load());
  consumer.join();
}

TEST(BoundedQueue, CloseWakesPopAndPushAndDiscards) {
  BoundedQueue<int> q(1);
  std::thread popper([&] {
    BoundedQueue<int> empty(1);
    std::thread closer([&] {
      std::this_thread::sleep_for(20ms);
      empty.close();
    });
    EXPECT_FALSE(empty.pop().has_value());
    closer.join();
  });
  popper.join();
  q.push(1);
  EXPECT_FALSE(q.closed());
  std::thread pusher([&] { q.push(2); });  // blocks: full
  std::this_thread::sleep_for(20ms);
  q.close();
  pusher.join();
  EXPECT_TRUE(q.closed());  // what tells a producer to stop producing
  EXPECT_EQ(q.size(), 0u);
  EXPECT_FALSE(q.pop().has_value());
  q.waitIdle();  // returns at once once closed
}

}  // namespace
}  // namespace msvio
