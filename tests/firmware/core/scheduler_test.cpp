// Scheduler on a fake clock: periods, ordering, skipped periods, timing statistics.
#include "firmware/core/sched/scheduler.hpp"

#include <gtest/gtest.h>

#include <vector>

namespace muitare::firmware {
namespace {

struct FakeTicks : TickSource {
  uint32_t t = 0;
  uint32_t now_ticks() override { return t; }
};

struct Log {
  std::vector<std::pair<int, TimeUs>> runs;
  FakeTicks* ticks = nullptr;
  uint32_t cost = 0;
};
struct Ctx {
  Log* log;
  int id;
};
void task(void* p, TimeUs now) {
  auto* c = static_cast<Ctx*>(p);
  c->log->runs.push_back({c->id, now});
  if (c->log->ticks) c->log->ticks->t += c->log->cost;
}

TEST(Scheduler, RunsEachTaskAtItsPeriodInOrder) {
  Scheduler s;
  Log log;
  Ctx a{&log, 0}, b{&log, 1};
  ASSERT_EQ(s.add(10, 0, task, &a, nullptr), Status::kOk);
  ASSERT_EQ(s.add(25, 0, task, &b, nullptr), Status::kOk);
  s.start(100);
  for (TimeUs t = 100; t <= 200; ++t) s.run_due(t, nullptr);
  int na = 0, nb = 0;
  for (auto& [id, t] : log.runs) (id == 0 ? na : nb)++;
  EXPECT_EQ(na, 11);  // 100, 110, ..., 200
  EXPECT_EQ(nb, 5);   // 100, 125, 150, 175, 200
  EXPECT_EQ(log.runs[0].first, 0);
  EXPECT_EQ(log.runs[1].first, 1);
  EXPECT_EQ(s.stats(0).count, 11u);
  EXPECT_EQ(s.stats(0).late, 0u);
}

TEST(Scheduler, SkipsLostPeriodsInsteadOfBursting) {
  Scheduler s;
  Log log;
  Ctx a{&log, 0};
  ASSERT_EQ(s.add(10, 0, task, &a, nullptr), Status::kOk);
  s.start(0);
  s.run_due(0, nullptr);
  s.run_due(55, nullptr);  // 5 periods late
  s.run_due(56, nullptr);  // not due again before 65
  s.run_due(65, nullptr);
  ASSERT_EQ(log.runs.size(), 3u);
  EXPECT_EQ(log.runs[1].second, 55u);
  EXPECT_EQ(log.runs[2].second, 65u);
  EXPECT_EQ(s.stats(0).late, 1u);
}

TEST(Scheduler, RefusesBadTasksAndTooMany) {
  Scheduler s;
  Log log;
  Ctx a{&log, 0};
  EXPECT_EQ(s.add(0, 0, task, &a, nullptr), Status::kInvalidArgument);
  EXPECT_EQ(s.add(1, 0, nullptr, &a, nullptr), Status::kInvalidArgument);
  for (size_t i = 0; i < config::kMaxTasks; ++i) EXPECT_EQ(s.add(1, 0, task, &a, nullptr), Status::kOk);
  EXPECT_EQ(s.add(1, 0, task, &a, nullptr), Status::kNoSpace);
}

TEST(Scheduler, MeasuresMaxP99AndOverruns) {
  Scheduler s;
  Log log;
  FakeTicks ticks;
  log.ticks = &ticks;
  Ctx a{&log, 0};
  ASSERT_EQ(s.add(1, 150, task, &a, nullptr), Status::kOk);
  s.start(0);
  for (TimeUs t = 0; t < 1000; ++t) {
    log.cost = (t % 100 == 0) ? 1000 : 100;  // 1 % of runs are slow
    s.run_due(t, &ticks);
  }
  const TaskStats& st = s.stats(0);
  EXPECT_EQ(st.count, 1000u);
  EXPECT_EQ(st.max_ticks, 1000u);
  EXPECT_EQ(st.overruns, 10u);
  // p99 sits in the 100-tick bucket (upper edge <= 100 * 1.25), p99.5 in the slow one.
  EXPECT_GE(st.p99_ticks(), 100u);
  EXPECT_LE(st.p99_ticks(), 125u);
  EXPECT_GE(st.percentile_ticks(0.995f), 896u);
}

TEST(TaskStats, BucketsCoverEveryValueWithin25Percent) {
  for (uint64_t t = 1; t < (1ull << 32); t = t * 3 / 2 + 1) {
    const uint32_t b = TaskStats::bucket_of(static_cast<uint32_t>(t));
    const uint32_t up = TaskStats::bucket_upper(b);
    ASSERT_GE(up, t);
    ASSERT_LE(static_cast<double>(up), static_cast<double>(t) * 1.25 + 1) << t;
  }
}

}  // namespace
}  // namespace muitare::firmware
