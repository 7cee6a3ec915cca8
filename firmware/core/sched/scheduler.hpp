// Fixed-period tasks on an injected clock (no OS timer inside): run_due(now) runs every task whose
// time has come, in the order they were added, at most once per call. A task that comes due a full
// period late or more runs once and skips the lost periods (counted in TaskStats::late) rather than
// running back-to-back to catch up. Execution time is measured with a TickSource when one is given.
#pragma once

#include <cstddef>
#include <cstdint>

#include "firmware/config.hpp"
#include "firmware/core/ports.hpp"
#include "firmware/core/sched/task_stats.hpp"
#include "shared/core/geometry.hpp"
#include "shared/core/status.hpp"

namespace muitare::firmware {

class Scheduler {
 public:
  using TaskFn = void (*)(void* ctx, TimeUs now);

  void reset() { n_ = 0; }
  // Returns the task's index through `id`; kNoSpace beyond kMaxTasks, kInvalidArgument for period 0.
  Status add(TimeUs period_us, uint32_t budget_ticks, TaskFn fn, void* ctx, size_t* id);
  // The first run of every task is at `now` (phase 0).
  void start(TimeUs now);
  void run_due(TimeUs now, TickSource* ticks);

  // The earliest time a task is due (UINT64_MAX with no tasks): a simulator may jump its clock there.
  TimeUs next_due() const {
    TimeUs t = ~static_cast<TimeUs>(0);
    for (size_t i = 0; i < n_; ++i)
      if (tasks_[i].next_due < t) t = tasks_[i].next_due;
    return t;
  }
  size_t task_count() const { return n_; }
  const TaskStats& stats(size_t id) const { return tasks_[id].stats; }

 private:
  struct Task {
    TimeUs period = 0;
    TimeUs next_due = 0;
    uint32_t budget = 0;
    TaskFn fn = nullptr;
    void* ctx = nullptr;
    TaskStats stats;
  };
  Task tasks_[config::kMaxTasks];
  size_t n_ = 0;
};

}  // namespace muitare::firmware
