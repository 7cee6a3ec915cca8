// The Cortex-M4 golden-vector image: runs the same deterministic scenario as the host (fw-golden),
// prints its lines over semihosting, then the instruction counts as BENCH lines. firmware/mcu/run
// compares the lines with firmware/mcu/golden/expected.txt.
#include <cstdint>

#include "firmware/golden/golden_scenario.hpp"
#include "firmware/golden/line_writer.hpp"
#include "firmware/mcu/semihosting.hpp"
#include "firmware/mcu/systick_ticks.hpp"

extern "C" uint32_t mcu_stack_unused_bytes();
extern "C" uint32_t mcu_stack_size_bytes();

namespace {

using muitare::firmware::golden::LineWriter;
namespace mcu = muitare::firmware::mcu;

mcu::SysTickTicks g_ticks;                                        // the single hardware timer
muitare::firmware::golden::GoldenScenario g_scenario(&g_ticks);  // the single agent, statically allocated

void emit(const char* line) { mcu::write_line(line); }

void bench(const char* name, uint64_t value, const char* unit) {
  LineWriter l;
  l.str("BENCH fw.mcu.").str(name).str(" ").dec(value).str(" ").str(unit);
  mcu::write_line(l.c_str());
}

}  // namespace

int main() {
  g_ticks.start();
  muitare::firmware::golden::ScenarioTiming timing;
  if (g_scenario.run(&emit, &timing) != muitare::Status::kOk) {
    mcu::write_line("mcu: scenario init failed");
    return 2;
  }
  const auto& agent = g_scenario.agent();
  const uint32_t k = mcu::kInstructionsPerTick;
  bench("downsample", timing.points ? timing.ingest_ticks * k / timing.points : 0, "instr/point");
  bench("end_of_scan", timing.scans ? timing.end_of_scan_ticks * k / timing.scans : 0, "instr");
  using muitare::firmware::TaskId;
  const auto& control = agent.task_stats(TaskId::kControl);
  bench("control_step", static_cast<uint64_t>(control.max_ticks) * k, "instr");
  bench("control_step_mean", control.count ? control.total_ticks * k / control.count : 0, "instr");
  const auto& link = agent.task_stats(TaskId::kLink);
  bench("link_poll_max", static_cast<uint64_t>(link.max_ticks) * k, "instr");
  const auto& kf = agent.task_stats(TaskId::kKeyframe);
  bench("keyframe_task_max", static_cast<uint64_t>(kf.max_ticks) * k, "instr");
  const auto& safety = agent.task_stats(TaskId::kSafety);
  bench("safety_task_max", static_cast<uint64_t>(safety.max_ticks) * k, "instr");
  bench("stack_used", mcu_stack_size_bytes() - mcu_stack_unused_bytes(), "B");
  bench("agent_object", sizeof(muitare::firmware::Agent), "B");
  return 0;
}
