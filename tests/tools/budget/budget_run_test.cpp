// tools/budget/run as a user runs it: the deterministic part of the real budgets.yaml (what CI checks),
// the statistics and --target scaling on a fake bench program whose figures are known, an exceeded
// budget, and hostile input (malformed or wrong budgets files, unknown task, unknown target class):
// exit status 2 with a clear message.
#include <gtest/gtest.h>
#include <fcntl.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "tests/tools/process.hpp"

namespace {

namespace fs = std::filesystem;
using muitare::testing::build_dir;
using muitare::testing::Child;
using muitare::testing::source_dir;

struct RunResult {
  int status = -1;
  std::string out, err;
};

RunResult run_budget(const std::vector<std::string>& args, int timeout_ms = 60000) {
  std::vector<std::string> argv{"/usr/bin/python3", source_dir() + "/tools/budget/run"};
  argv.insert(argv.end(), args.begin(), args.end());
  static int n = 0;
  Child c(argv, "budget" + std::to_string(n++));
  RunResult r;
  EXPECT_TRUE(c.started());
  r.status = c.wait(timeout_ms);
  r.out = c.out();
  r.err = c.err();
  return r;
}

// One parsed table row: kind, budget, measured (numbers only), status.
struct TableRow {
  std::string kind, status;
  double budget = 0, measured = 0;
  bool has_measured = false;
};
double leading_number(std::string s) {
  std::string digits;
  for (char ch : s) {
    if (ch == ',') continue;
    if ((ch >= '0' && ch <= '9') || ch == '.' || ch == '-' || ch == 'e' || ch == '+') digits += ch;
    else break;
  }
  return digits.empty() ? 0 : std::atof(digits.c_str());
}
// Rows of the table: lines between the dashed rule and the summary line, columns split on 2+ spaces.
std::map<std::string, TableRow> parse_table(const std::string& out) {
  std::map<std::string, TableRow> rows;
  std::istringstream in(out);
  std::string line;
  bool in_table = false;
  while (std::getline(in, line)) {
    if (line.rfind("----", 0) == 0) {
      in_table = true;
      continue;
    }
    if (!in_table) continue;
    if (line.rfind("budget:", 0) == 0) break;
    std::vector<std::string> cells;
    size_t i = 0;
    while (i < line.size()) {
      while (i < line.size() && line[i] == ' ') ++i;
      size_t j = i;
      while (j < line.size() && !(line[j] == ' ' && j + 1 < line.size() && line[j + 1] == ' ')) ++j;
      if (j > i) cells.push_back(line.substr(i, j - i));
      i = j;
    }
    if (cells.size() < 4) continue;
    TableRow r;
    r.kind = cells[1];
    r.budget = leading_number(cells[2]);
    r.status = cells.back();
    r.has_measured = cells[3] != "n/a";
    r.measured = r.has_measured ? leading_number(cells[3]) : 0;
    rows[cells[0]] = r;
  }
  return rows;
}

class TempDir {
 public:
  TempDir() {
    char tmpl[] = "/tmp/muitare-budget-test-XXXXXX";
    const char* p = ::mkdtemp(tmpl);
    path_ = p != nullptr ? p : "/tmp";
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  std::string write(const std::string& name, const std::string& text, bool executable = false) const {
    const std::string p = path_ + "/" + name;
    std::ofstream(p) << text;
    if (executable) fs::permissions(p, fs::perms::owner_all);
    return p;
  }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

// The parts of a budgets file every test shares; `tasks` is appended under "tasks:".
std::string budgets_with(const std::string& tasks, int repeats = 11) {
  return "version: 1\nrepeats: " + std::to_string(repeats) +
         "\n"
         "sim: {world: rooms, agents: 1, strategy: tare, seed: 1, time_cap_s: 5}\n"
         "target_classes:\n"
         "  host: {factor: 1.0, comment: this machine}\n"
         "  slow: {factor: 2.0, comment: twice as slow}\n"
         "  agent_only: {factor: 4.0, groups: [firmware], comment: agent computer}\n"
         "tasks:\n" +
         tasks;
}

// A fake bench program: its n-th run prints "BENCH fake.t n us" (n = 1, 2, ...), counted in a file.
std::string fake_bench(const TempDir& dir) {
  return dir.write("bench-fake",
                   "#!/bin/sh\n"
                   "f=" + dir.path() + "/count\n"
                   "c=$(cat \"$f\" 2>/dev/null || echo 0); c=$((c + 1)); echo $c > \"$f\"\n"
                   "case \"$MUITARE_BENCH_ONLY\" in fake*) ;; *) exit 0 ;; esac\n"
                   "echo \"BENCH fake.t $c us\"\n",
                   true);
}

std::string host_task(const std::string& name, const std::string& group, const std::string& stat, double budget,
                      const std::string& program, const std::string& line = "fake.t") {
  return "  - name: " + name + "\n    group: " + group + "\n    kind: host_timing\n    stat: " + stat +
         "\n    unit: us\n    budget: " + std::to_string(budget) + "\n    measure: {from: bench, program: " + program +
         ", line: " + line + "}\n    comment: test\n";
}

std::string model_task(const std::string& name, double budget, const std::string& line = "budget.bus_model.fd.n3") {
  return "  - name: " + name + "\n    group: bus\n    kind: model\n    unit: \"%\"\n    budget: " + std::to_string(budget) +
         "\n    measure: {from: model, program: bench-budget, line: " + line + "}\n    comment: test\n";
}

// ------------------------------------------------------------------------------------------ the real file

TEST(BudgetRun, DeterministicPartOfTheRealBudgetsIsWithinBudget) {
  // Its own MCU build dir: test_fw_golden builds BUILD/firmware-mcu and may run at the same time.
  const std::string mcu = build_dir() + "/budget-test-mcu";
  const RunResult r = run_budget({build_dir(), "--deterministic-only", "--mcu-build", mcu}, 600000);
  if (r.status == 3 && r.out.find("ARM tools missing") != std::string::npos)
    GTEST_SKIP() << "ARM toolchain or qemu-system-arm missing: " << r.out;
  ASSERT_EQ(r.status, 0) << r.out << r.err;
  const auto rows = parse_table(r.out);
  // Every deterministic task of budgets.yaml is there, and nothing else.
  const RunResult list = run_budget({build_dir(), "--list"});
  ASSERT_EQ(list.status, 0) << list.err;
  std::istringstream in(list.out);
  std::string line;
  size_t deterministic = 0;
  while (std::getline(in, line)) {
    if (line.rfind("target ", 0) == 0) continue;
    const std::string name = line.substr(0, line.find(' '));
    const bool host = line.find("host ") != std::string::npos || line.find(" sim ") != std::string::npos;
    EXPECT_EQ(rows.count(name), host ? 0u : 1u) << name;
    if (!host) ++deterministic;
  }
  EXPECT_EQ(rows.size(), deterministic);
  for (const auto& [name, row] : rows) {
    EXPECT_EQ(row.status, "OK") << name;
    EXPECT_TRUE(row.has_measured) << name;
    EXPECT_GT(row.measured, 0) << name;
    EXPECT_LE(row.measured, row.budget) << name;
    EXPECT_EQ(row.kind.rfind("host", 0), std::string::npos) << name;
  }
  // Figures that must be in the table, with values only the real measurements give.
  ASSERT_TRUE(rows.count("fw.mcu.downsample.point"));
  ASSERT_TRUE(rows.count("fw.mcu.downsample.chunk"));
  EXPECT_NEAR(rows.at("fw.mcu.downsample.chunk").measured, 256 * rows.at("fw.mcu.downsample.point").measured, 1.0);
  ASSERT_TRUE(rows.count("bus.model.fd.n1") && rows.count("bus.model.fd.n3"));
  EXPECT_NEAR(rows.at("bus.model.fd.n3").measured, 3 * rows.at("bus.model.fd.n1").measured, 0.2);
  EXPECT_NE(r.out.find("0 over, 0 not measured"), std::string::npos) << r.out;
}

TEST(BudgetRun, DeterministicOnlyRunsNoHostTiming) {
  TempDir dir;
  const std::string bench = fake_bench(dir);
  const std::string yaml = dir.write("b.yaml", budgets_with(host_task("fw.x", "firmware", "median", 100, bench) +
                                                            model_task("bus.y", 90)));
  const RunResult r = run_budget({build_dir(), "--budgets", yaml, "--deterministic-only"});
  ASSERT_EQ(r.status, 0) << r.out << r.err;
  const auto rows = parse_table(r.out);
  EXPECT_EQ(rows.count("fw.x"), 0u);
  EXPECT_EQ(rows.count("bus.y"), 1u);
  EXPECT_FALSE(fs::exists(dir.path() + "/count")) << "the host bench ran";
}

// ------------------------------------------------------------------------------------------ statistics, scaling

TEST(BudgetRun, MedianAndP99AreOverRepeatedRuns) {
  TempDir dir;
  const std::string bench = fake_bench(dir);
  // 11 runs print 1..11: median 6, p99 10.9 (linear interpolation between the two largest).
  const std::string yaml = dir.write(
      "b.yaml", budgets_with(host_task("fw.med", "firmware", "median", 100, bench) +
                             host_task("fw.p99", "firmware", "p99", 100, bench)));
  const RunResult r = run_budget({build_dir(), "--budgets", yaml});
  ASSERT_EQ(r.status, 0) << r.out << r.err;
  const auto rows = parse_table(r.out);
  ASSERT_TRUE(rows.count("fw.med") && rows.count("fw.p99")) << r.out;
  EXPECT_DOUBLE_EQ(rows.at("fw.med").measured, 6.0);
  EXPECT_NEAR(rows.at("fw.p99").measured, 10.9, 0.01);
  EXPECT_EQ(muitare::testing::read_file(dir.path() + "/count"), "11\n") << "one series of runs serves both tasks";
}

TEST(BudgetRun, TargetClassScalesHostTimingsOfItsGroups) {
  TempDir dir;
  const std::string bench = fake_bench(dir);
  const std::string tasks = host_task("fw.med", "firmware", "median", 10, bench) +
                            host_task("server.med", "server", "median", 10, bench) + model_task("bus.y", 90);
  const std::string yaml = dir.write("b.yaml", budgets_with(tasks, 5));  // runs print 1..5: median 3
  {
    const RunResult r = run_budget({build_dir(), "--budgets", yaml});
    ASSERT_EQ(r.status, 0) << r.out << r.err;
    EXPECT_DOUBLE_EQ(parse_table(r.out).at("fw.med").measured, 3.0);
  }
  {
    fs::remove(dir.path() + "/count");
    const RunResult r = run_budget({build_dir(), "--budgets", yaml, "--target", "slow"});  // x2 everywhere: 6 <= 10
    ASSERT_EQ(r.status, 0) << r.out << r.err;
    const auto rows = parse_table(r.out);
    EXPECT_DOUBLE_EQ(rows.at("fw.med").measured, 6.0);
    EXPECT_DOUBLE_EQ(rows.at("server.med").measured, 6.0);
    const double bus_host = rows.at("bus.y").measured;
    EXPECT_GT(bus_host, 0);
    EXPECT_NE(r.out.find("(host 3.00)"), std::string::npos) << r.out;
  }
  {
    fs::remove(dir.path() + "/count");
    // x4 on firmware only: 12 > 10 is over; the server row and the model stay as measured.
    const RunResult r = run_budget({build_dir(), "--budgets", yaml, "--target", "agent_only"});
    EXPECT_EQ(r.status, 1) << r.out << r.err;
    const auto rows = parse_table(r.out);
    EXPECT_DOUBLE_EQ(rows.at("fw.med").measured, 12.0);
    EXPECT_EQ(rows.at("fw.med").status, "OVER");
    EXPECT_DOUBLE_EQ(rows.at("server.med").measured, 3.0);
    EXPECT_EQ(rows.at("server.med").status, "OK");
    EXPECT_EQ(rows.at("bus.y").status, "OK");
  }
}

TEST(BudgetRun, ExceededBudgetExitsOneAndSaysOver) {
  TempDir dir;
  const std::string yaml = dir.write("b.yaml", budgets_with(model_task("bus.tight", 1.0) + model_task("bus.loose", 99)));
  const RunResult r = run_budget({build_dir(), "--budgets", yaml});
  EXPECT_EQ(r.status, 1) << r.out << r.err;
  const auto rows = parse_table(r.out);
  ASSERT_TRUE(rows.count("bus.tight")) << r.out;
  EXPECT_EQ(rows.at("bus.tight").status, "OVER");
  EXPECT_EQ(rows.at("bus.loose").status, "OK");
  EXPECT_NE(r.out.find("1 ok, 1 over"), std::string::npos) << r.out;
  // The margin is negative for the row over budget.
  EXPECT_NE(r.out.find("%  OVER"), std::string::npos);
}

TEST(BudgetRun, OnlySelectsTasks) {
  TempDir dir;
  const std::string yaml = dir.write("b.yaml", budgets_with(model_task("bus.a", 99) + model_task("bus.b", 1.0)));
  const std::string json = dir.path() + "/rows.json";
  const RunResult r = run_budget({build_dir(), "--budgets", yaml, "--only", "bus.a", "--json", json});
  EXPECT_EQ(r.status, 0) << r.out << r.err;
  const auto rows = parse_table(r.out);
  EXPECT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows.count("bus.a"), 1u);
  // The same rows as JSON for scripts.
  const std::string text = muitare::testing::read_file(json);
  EXPECT_NE(text.find("\"task\": \"bus.a\""), std::string::npos) << text;
  EXPECT_NE(text.find("\"status\": \"OK\""), std::string::npos) << text;
  EXPECT_EQ(text.find("bus.b"), std::string::npos) << text;
}

// ------------------------------------------------------------------------------------------ not measurable

TEST(BudgetRun, MissingOrFailingProgramIsNotMeasuredExitThree) {
  TempDir dir;
  const std::string failing = dir.write("bench-fails", "#!/bin/sh\necho boom >&2\nexit 1\n", true);
  const std::string silent = dir.write("bench-silent", "#!/bin/sh\necho 'BENCH fake.t notanumber us'\n", true);
  const std::string yaml = dir.write(
      "b.yaml", budgets_with(host_task("fw.missing", "firmware", "median", 10, dir.path() + "/no-such-bench") +
                             host_task("fw.fails", "firmware", "median", 10, failing) +
                             host_task("fw.silent", "firmware", "median", 10, silent) + model_task("bus.y", 90)));
  const RunResult r = run_budget({build_dir(), "--budgets", yaml});
  EXPECT_EQ(r.status, 3) << r.out << r.err;
  const auto rows = parse_table(r.out);
  for (const char* name : {"fw.missing", "fw.fails", "fw.silent"}) {
    ASSERT_TRUE(rows.count(name)) << r.out;
    EXPECT_EQ(rows.at(name).status, "n/a") << name;
  }
  EXPECT_EQ(rows.at("bus.y").status, "OK");
  EXPECT_NE(r.out.find("not built"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("boom"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("printed no 'BENCH fake.t' line"), std::string::npos) << r.out;
}

// ------------------------------------------------------------------------------------------ hostile input

void expect_input_error(const std::vector<std::string>& args, const std::string& message) {
  const RunResult r = run_budget(args);
  EXPECT_EQ(r.status, 2) << r.out << r.err;
  EXPECT_NE(r.err.find(message), std::string::npos) << "stderr: " << r.err;
  EXPECT_EQ(r.out.find("----"), std::string::npos) << "no table on bad input";
}

TEST(BudgetRun, MalformedBudgetsFileExitsTwo) {
  TempDir dir;
  const std::string b = build_dir();
  expect_input_error({b, "--budgets", dir.write("a.yaml", "version: 1\ntasks: [\n  {name: x")}, "not valid YAML");
  expect_input_error({b, "--budgets", dir.write("b.yaml", "- just\n- a list\n")}, "top level must be a mapping");
  expect_input_error({b, "--budgets", dir.write("c.yaml", "")}, "top level must be a mapping");
  expect_input_error({b, "--budgets", dir.write("d.yaml", std::string("\xff\xfe\x00garbage", 10))}, "budget:");
  expect_input_error({b, "--budgets", dir.path() + "/absent.yaml"}, "cannot read");
  expect_input_error({b, "--budgets", dir.write("e.yaml", budgets_with("").replace(0, 10, "version: 7"))},
                     "version must be 1");
  expect_input_error({b, "--budgets", dir.write("f.yaml", budgets_with(""))}, "'tasks' must be a non-empty list");
}

TEST(BudgetRun, WrongTaskFieldsExitTwoNamingTheTask) {
  TempDir dir;
  const std::string b = build_dir();
  auto check = [&](const std::string& file, const std::string& tasks, const std::string& message) {
    expect_input_error({b, "--budgets", dir.write(file, budgets_with(tasks))}, message);
  };
  std::string t = model_task("bus.neg", 5);
  check("neg.yaml", t.replace(t.find("budget: "), 16, "budget: -3"), "task bus.neg: budget must be a positive number");
  t = model_task("bus.str", 5);
  check("str.yaml", t.replace(t.find("budget: "), 16, "budget: lots"), "task bus.str: budget must be a positive number");
  t = model_task("bus.src", 5);
  check("src.yaml", t.replace(t.find("from: model"), 11, "from: oracle"), "unknown measure source 'oracle'");
  t = model_task("bus.kind", 5);
  check("kind.yaml", t.replace(t.find("kind: model"), 11, "kind: vibes"), "unknown kind 'vibes'");
  check("dup.yaml", model_task("bus.dup", 5) + model_task("bus.dup", 6), "task bus.dup appears twice");
  t = model_task("bus.nocomment", 5);
  check("nocomment.yaml", t.substr(0, t.find("    comment")), "missing comment");
  check("nostat.yaml", "  - name: fw.x\n    group: firmware\n    kind: host_timing\n    unit: us\n    budget: 1\n"
                       "    measure: {from: bench, program: p, line: fw.x}\n    comment: c\n",
        "needs stat: median or p99");
  check("mismatch.yaml", "  - name: fw.x\n    group: firmware\n    kind: instructions\n    unit: i\n    budget: 1\n"
                         "    measure: {from: bench, program: p, line: fw.x}\n    comment: c\n",
        "a instructions figure cannot come from 'bench'");
  check("star.yaml", "  - name: fw.x\n    group: firmware\n    kind: sim\n    unit: u\n    budget: 1\n"
                     "    measure: {from: sim, path: \"a[*].b\"}\n    comment: c\n",
        "needs reduce: max");
  check("extra.yaml", model_task("bus.extra", 5) + "    colour: blue\n", "unknown key(s) colour");
}

TEST(BudgetRun, UnknownTaskTargetOrOptionExitsTwo) {
  TempDir dir;
  const std::string b = build_dir();
  const std::string yaml = dir.write("b.yaml", budgets_with(model_task("bus.a", 99)));
  expect_input_error({b, "--budgets", yaml, "--only", "bus.a,bus.nope"}, "unknown task(s) bus.nope");
  expect_input_error({b, "--budgets", yaml, "--target", "cray-1"}, "unknown target class 'cray-1'");
  expect_input_error({b, "--budgets", yaml, "--frobnicate"}, "unrecognized arguments");
  expect_input_error({b, "--budgets", yaml, "--repeats", "0"}, "--repeats must be 1..1000");
  expect_input_error({dir.path() + "/no-build", "--budgets", yaml}, "does not exist");
  expect_input_error({b, "--only", "server.plan_local", "--deterministic-only"}, "no deterministic task selected");
  expect_input_error({}, "the following arguments are required");
  // A bad class definition in the file.
  std::string bad = budgets_with(model_task("bus.a", 99));
  bad.replace(bad.find("factor: 2.0"), 11, "factor: -2");
  expect_input_error({b, "--budgets", dir.write("c.yaml", bad)}, "target class 'slow' needs a positive factor");
}

}  // namespace
