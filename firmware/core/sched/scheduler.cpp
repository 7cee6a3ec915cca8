#include "firmware/core/sched/scheduler.hpp"

namespace muitare::firmware {

uint32_t TaskStats::bucket_of(uint32_t t) {
  if (t < 4) return t;  // buckets 0..3 are exact
  uint32_t msb = 31;
  while ((t >> msb) == 0) --msb;  // msb >= 2
  const uint32_t sub = (t >> (msb - 2)) & 3u;  // two bits below the leading one
  const uint32_t b = 4 * (msb - 1) + sub;      // msb 2 -> 4..7, msb 3 -> 8..11, ...
  return b < config::kTimingBuckets ? b : config::kTimingBuckets - 1;
}

uint32_t TaskStats::bucket_upper(uint32_t b) {
  if (b < 4) return b;
  const uint32_t msb = b / 4 + 1, sub = b % 4;
  if (msb > 31) return 0xFFFFFFFFu;
  // Largest t with this leading bit and sub-bits.
  const uint64_t up = (static_cast<uint64_t>(4u + sub + 1u) << (msb - 2)) - 1u;
  return up > 0xFFFFFFFFu ? 0xFFFFFFFFu : static_cast<uint32_t>(up);
}

void TaskStats::record(uint32_t ticks, uint32_t budget) {
  ++count;
  total_ticks += ticks;
  if (ticks > max_ticks) max_ticks = ticks;
  if (budget != 0 && ticks > budget) ++overruns;
  ++histogram[bucket_of(ticks)];
}

uint32_t TaskStats::percentile_ticks(float q) const {
  if (count == 0) return 0;
  // The ceil(q * count)-th smallest run (1-based), read at its bucket's upper edge.
  const float want = q * static_cast<float>(count);
  uint32_t rank = static_cast<uint32_t>(want);
  if (static_cast<float>(rank) < want) ++rank;
  if (rank == 0) rank = 1;
  uint32_t seen = 0;
  for (uint32_t b = 0; b < config::kTimingBuckets; ++b) {
    seen += histogram[b];
    if (seen >= rank) {
      const uint32_t up = bucket_upper(b);
      return up < max_ticks ? up : max_ticks;
    }
  }
  return max_ticks;
}

Status Scheduler::add(TimeUs period, uint32_t budget, TaskFn fn, void* ctx, size_t* id) {
  if (period == 0 || fn == nullptr) return Status::kInvalidArgument;
  if (n_ == config::kMaxTasks) return Status::kNoSpace;
  tasks_[n_] = Task{period, 0, budget, fn, ctx, TaskStats{}};
  if (id != nullptr) *id = n_;
  ++n_;
  return Status::kOk;
}

void Scheduler::start(TimeUs now) {
  for (size_t i = 0; i < n_; ++i) tasks_[i].next_due = now;
}

void Scheduler::run_due(TimeUs now, TickSource* ticks) {
  for (size_t i = 0; i < n_; ++i) {
    Task& t = tasks_[i];
    if (now < t.next_due) continue;
    if (now - t.next_due >= t.period) {
      ++t.stats.late;
      t.next_due = now + t.period;
    } else {
      t.next_due += t.period;
    }
    const uint32_t t0 = ticks != nullptr ? ticks->now_ticks() : 0;
    t.fn(t.ctx, now);
    const uint32_t t1 = ticks != nullptr ? ticks->now_ticks() : 0;
    t.stats.record(t1 - t0, t.budget);
  }
}

}  // namespace muitare::firmware
