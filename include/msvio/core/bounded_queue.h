#pragma once
/// @file BoundedQueue<T>: the one queue type between threads (STYLE 4: "a separate threaded
/// wrapper with bounded queues serves live use"). A FIFO with a capacity, a policy for a full
/// queue, and a count of items in progress so that a producer can wait until everything it handed
/// over is finished (waitIdle, as the estimator's flush() does). It replaces the hand-written
/// deque + condition-variable pairs that the estimator's threads had each built (docs/architecture.md,
/// "Stages and one threading shell").
///
/// Overflow policies:
///   - kBlock: push() waits for room. Nothing is lost, so an offline run stays a pure function of
///     its input (the pipelined mode, docs/pipeline.md).
///   - kDropOldest: push() removes the oldest item to make room. For live input that must never
///     stall its producer (the real-time back-end, where a late keyframe is worth less than the
///     camera thread's next frame).
/// Independently of the capacity, push() can remove queued items that the new one makes obsolete
/// (the real-time back-end: a newer keyframe replaces a waiting one, a reset removes waiting
/// keyframes); the removed items are returned so the producer can report them.

#include <condition_variable>
#include <cstddef>
#include <deque>
#include <mutex>
#include <optional>
#include <type_traits>
#include <utility>
#include <vector>

namespace msvio {

/// The `obsolete` predicate of a push that removes nothing (no scan of the queue).
struct KeepQueued {
  template <class U>
  bool operator()(const U&) const {
    return false;
  }
};

enum class QueueOverflow {
  kBlock,       ///< push() waits until there is room (nothing is dropped)
  kDropOldest,  ///< push() removes the oldest queued item while the queue is full
};

template <class T>
class BoundedQueue {
 public:
  /// capacity: items queued at most (≥ 1; 0 is taken as 1) [-].
  explicit BoundedQueue(size_t capacity, QueueOverflow overflow = QueueOverflow::kBlock)
      : capacity_(capacity > 0 ? capacity : 1), overflow_(overflow) {}
  BoundedQueue(const BoundedQueue&) = delete;
  BoundedQueue& operator=(const BoundedQueue&) = delete;

  /// Appends `item` and returns what was removed to admit it, oldest first: the queued items for
  /// which obsolete(queued) is true, then (kDropOldest) the oldest ones while the queue is full.
  /// kBlock: waits while the queue is full. After close() the item is discarded.
  template <class Obsolete>
  std::vector<T> push(T item, Obsolete obsolete) {
    std::vector<T> removed;
    {
      std::unique_lock<std::mutex> lk(mu_);
      if constexpr (!std::is_same_v<std::decay_t<Obsolete>, KeepQueued>) {
        for (auto it = items_.begin(); it != items_.end();) {
          if (obsolete(static_cast<const T&>(*it))) {
            removed.push_back(std::move(*it));
            it = items_.erase(it);
          } else {
            ++it;
          }
        }
      }
      if (overflow_ == QueueOverflow::kBlock) {
        changed_.wait(lk, [this] { return closed_ || items_.size() < capacity_; });
      } else {
        while (items_.size() >= capacity_) {
          removed.push_back(std::move(items_.front()));
          items_.pop_front();
        }
      }
      if (closed_) return removed;
      items_.push_back(std::move(item));
    }
    not_empty_.notify_one();
    return removed;
  }
  std::vector<T> push(T item) { return push(std::move(item), KeepQueued{}); }

  /// Waits for an item and returns the oldest; it counts as in progress until done(). nullopt once
  /// the queue is closed (items still queued then are discarded).
  std::optional<T> pop() {
    std::unique_lock<std::mutex> lk(mu_);
    not_empty_.wait(lk, [this] { return closed_ || !items_.empty(); });
    if (closed_) return std::nullopt;
    const bool was_full = items_.size() >= capacity_;
    std::optional<T> out(std::move(items_.front()));
    items_.pop_front();
    ++in_progress_;
    lk.unlock();
    // Only a blocked push() waits for room; waking the other waiters (waitIdle) after every item
    // would only make them re-check and sleep again.
    if (was_full) changed_.notify_all();
    return out;
  }

  /// The item of an earlier pop() is finished.
  void done() {
    bool idle = false;
    {
      std::lock_guard<std::mutex> lk(mu_);
      if (in_progress_ > 0) --in_progress_;
      idle = items_.empty() && in_progress_ == 0;
    }
    if (idle) changed_.notify_all();
  }

  /// Waits until every pushed item has been popped and finished (done()), or the queue is closed.
  void waitIdle() {
    std::unique_lock<std::mutex> lk(mu_);
    changed_.wait(lk, [this] { return closed_ || (items_.empty() && in_progress_ == 0); });
  }

  /// Wakes every waiter for good: queued items are discarded, push() discards, pop() returns nullopt.
  void close() {
    {
      std::lock_guard<std::mutex> lk(mu_);
      closed_ = true;
      items_.clear();
    }
    not_empty_.notify_all();
    changed_.notify_all();
  }

  /// True after close(): a producer stops producing.
  bool closed() const {
    std::lock_guard<std::mutex> lk(mu_);
    return closed_;
  }

  size_t size() const {
    std::lock_guard<std::mutex> lk(mu_);
    return items_.size();
  }
  size_t capacity() const { return capacity_; }

 private:
  mutable std::mutex mu_;
  std::condition_variable not_empty_;  // pop() waits for an item
  std::condition_variable changed_;    // push() waits for room, waitIdle() for an idle queue
  std::deque<T> items_;
  const size_t capacity_;
  const QueueOverflow overflow_;
  size_t in_progress_ = 0;
  bool closed_ = false;
};

}  // namespace msvio
