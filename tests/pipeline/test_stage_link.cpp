// StageLink<T> (pipeline/stage_link.h), the shell's one hand-over: inline it runs the consumer in
// push() and lets exceptions through to the producer's guard; threaded it keeps the order, flush()
// waits for the item in progress, an exception stops at its thread (on_error), and a real-time
// style push replaces the obsolete queued items.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "msvio/pipeline/stage_link.h"

namespace msvio {
namespace {

using namespace std::chrono_literals;

TEST(StageLink, InlineRunsTheConsumerInPush) {
  std::vector<int> got;
  StageLink<int> link(
      false, 4, QueueOverflow::kBlock, [&](int& v) { got.push_back(v); }, nullptr);
  EXPECT_FALSE(link.threaded());
  link.push(1);
  EXPECT_EQ(got, (std::vector<int>{1}));
  StageLink<int> throwing(
      false, 4, QueueOverflow::kBlock, [](int&) { throw std::runtime_error("boom"); }, nullptr);
  EXPECT_THROW(throwing.push(1), std::runtime_error);  // the producer's guard handles it
  EXPECT_EQ(link.threadCpuSeconds(), 0.0);
}

TEST(StageLink, ThreadedKeepsOrderAndFlushWaits) {
  std::vector<int> got;
  StageLink<int> link(
      true, 8, QueueOverflow::kBlock,
      [&](int& v) {
        if (v % 100 == 0) std::this_thread::sleep_for(1ms);
        got.push_back(v);
      },
      nullptr);
  EXPECT_TRUE(link.threaded());
  for (int i = 0; i < 500; ++i) link.push(i);
  link.flush();
  ASSERT_EQ(got.size(), 500u);
  for (int i = 0; i < 500; ++i) EXPECT_EQ(got[static_cast<size_t>(i)], i);
  EXPECT_GT(link.threadCpuSeconds(), 0.0);
}

TEST(StageLink, ExceptionsStopAtTheLinksThread) {
  std::vector<std::string> errors;
  std::vector<int> got;
  StageLink<int> link(
      true, 8, QueueOverflow::kBlock,
      [&](int& v) {
        if (v == 2) throw std::runtime_error("bad item");
        got.push_back(v);
      },
      [&](int& v, const std::string& what) { errors.push_back(std::to_string(v) + ": " + what); });
  for (int i = 1; i <= 3; ++i) link.push(i);
  link.flush();
  EXPECT_EQ(got, (std::vector<int>{1, 3}));
  EXPECT_EQ(errors, (std::vector<std::string>{"2: bad item"}));
}

TEST(StageLink, ANewerItemReplacesAnObsoleteQueuedOne) {
  std::atomic<bool> release{false};
  std::vector<int> got;
  StageLink<int> link(
      true, 8, QueueOverflow::kDropOldest,
      [&](int& v) {
        while (!release) std::this_thread::sleep_for(1ms);
        got.push_back(v);
      },
      nullptr);
  link.push(0);  // in progress, held
  std::this_thread::sleep_for(20ms);
  auto odd = [](const int& v) { return v % 2 == 1; };
  EXPECT_TRUE(link.push(1, odd).empty());
  const std::vector<int> removed = link.push(3, odd);  // replaces the waiting 1
  EXPECT_EQ(removed, (std::vector<int>{1}));
  release = true;
  link.flush();
  EXPECT_EQ(got, (std::vector<int>{0, 3}));
}

}  // namespace
}  // namespace msvio
