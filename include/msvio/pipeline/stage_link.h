#pragma once
/// @file StageLink<T>: one hand-over between two stages of the estimator's threading shell
/// (docs/architecture.md, "Stages and one threading shell"). A link is either inline — push()
/// runs the consumer at once on the producer's thread — or threaded: push() enqueues into a
/// BoundedQueue and a thread of the link's own runs the consumer on each item in order. The
/// producer's code is the same either way, which is how the sequential, pipelined and real-time
/// modes share one code path: they differ only in which links have a thread.
///
/// Exceptions stop at the link's thread (docs/pipeline.md, "No exception leaves a thread"): one
/// that escapes the consumer there is handed to on_error with the item. An inline link lets it
/// propagate to the producer, whose own guard then handles it as before.

#include <atomic>
#include <ctime>
#include <exception>
#include <functional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "msvio/core/bounded_queue.h"

namespace msvio {

template <class T>
class StageLink {
 public:
  using Consumer = std::function<void(T&)>;
  /// Called on the link's thread with the item whose consumer threw and the exception's message.
  using ErrorHandler = std::function<void(T&, const std::string&)>;

  /// threaded: false runs the consumer inline in push(); capacity and overflow configure the
  /// queue of a threaded link (unused inline).
  StageLink(bool threaded, size_t capacity, QueueOverflow overflow, Consumer consume, ErrorHandler on_error)
      : queue_(capacity, overflow), consume_(std::move(consume)), on_error_(std::move(on_error)) {
    if (threaded) thread_ = std::thread([this] { loop(); });
  }
  StageLink(const StageLink&) = delete;
  StageLink& operator=(const StageLink&) = delete;
  ~StageLink() { stop(); }

  bool threaded() const { return thread_.joinable(); }

  /// Hands `item` to the consumer. Threaded: returns the queued items the push removed (see
  /// BoundedQueue::push; `obsolete` selects them); inline: runs the consumer now, removes nothing.
  template <class Obsolete>
  std::vector<T> push(T item, Obsolete obsolete) {
    if (!threaded()) {
      consume_(item);
      return {};
    }
    return queue_.push(std::move(item), std::move(obsolete));
  }
  std::vector<T> push(T item) { return push(std::move(item), KeepQueued{}); }

  /// Waits until the consumer has finished every item pushed so far (inline: returns at once).
  void flush() {
    if (threaded()) queue_.waitIdle();
  }

  /// Stops the thread; items still queued are discarded. Idempotent.
  void stop() {
    if (!thread_.joinable()) return;
    queue_.close();
    thread_.join();
  }

  /// CPU time of the link's thread, sampled whenever its queue ran dry (0 inline) [s]. Reported
  /// only; after flush() it covers every item.
  double threadCpuSeconds() const { return cpu_s_.load(std::memory_order_relaxed); }

 private:
  void loop() {
    while (std::optional<T> item = queue_.pop()) {
      try {
        consume_(*item);
      } catch (const std::exception& e) {
        on_error_(*item, e.what());
      } catch (...) {
        on_error_(*item, "unknown exception");
      }
      if (queue_.size() == 0) {
        // Reading the clock (a system call) only when the queue runs dry is enough: flush()
        // returns only once it is empty, after this sample.
        timespec cpu{};
        clock_gettime(CLOCK_THREAD_CPUTIME_ID, &cpu);
        cpu_s_.store(static_cast<double>(cpu.tv_sec) + 1e-9 * static_cast<double>(cpu.tv_nsec),
                     std::memory_order_relaxed);
      }
      queue_.done();
    }
  }

  BoundedQueue<T> queue_;
  Consumer consume_;
  ErrorHandler on_error_;
  std::atomic<double> cpu_s_{0.0};
  std::thread thread_;  // last: started once everything it uses exists
};

}  // namespace msvio
