#include "firmware/linux/timing_line.hpp"

#include <sys/resource.h>

#include <cstdio>

namespace muitare::firmware::linux_agent {

ProcessCpu process_cpu() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  const auto seconds = [](const timeval& t) { return static_cast<double>(t.tv_sec) + static_cast<double>(t.tv_usec) * 1e-6; };
  return {seconds(ru.ru_utime), seconds(ru.ru_stime)};
}

int format_timing_line(const Agent& agent, const ProcessCpu& cpu, double wall_s, char* out, size_t size) {
  if (out == nullptr || size == 0) return 0;
  const auto ms = [](uint64_t ticks) { return static_cast<double>(ticks) * 1e-6; };
  const auto us = [](uint32_t ticks) { return static_cast<double>(ticks) * 1e-3; };
  const struct {
    const char* name;
    const TaskStats& s;
  } parts[] = {{"link", agent.task_stats(TaskId::kLink)},
               {"control", agent.task_stats(TaskId::kControl)},
               {"keyframe", agent.task_stats(TaskId::kKeyframe)},
               {"safety", agent.task_stats(TaskId::kSafety)},
               {"ingest", agent.ingest_stats()}};
  size_t used = 0;
  int wanted = 0;
  // Appends one piece; once the buffer is full the rest is only counted (snprintf's own rule).
  const auto append = [&](int n) {
    if (n < 0) return;
    wanted += n;
    used = used + static_cast<size_t>(n) < size ? used + static_cast<size_t>(n) : size - 1;
  };
  append(std::snprintf(out, size, "muitare-agent: timing"));
  for (const auto& part : parts)
    append(std::snprintf(out + used, size - used, " %s=%u/%.0fms/p99=%.0fus/max=%.0fus/late=%u", part.name, part.s.count,
                         ms(part.s.total_ticks), us(part.s.p99_ticks()), us(part.s.max_ticks), part.s.late));
  append(std::snprintf(out + used, size - used, " cpu=%.2fs (user %.2f) wall=%.1fs", cpu.user_s + cpu.system_s, cpu.user_s,
                       wall_s));
  return wanted;
}

}  // namespace muitare::firmware::linux_agent
