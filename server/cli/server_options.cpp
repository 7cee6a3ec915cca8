#include "server/cli/server_options.hpp"

#include <cmath>
#include <cstdlib>

#include "shared/bus/address.hpp"

namespace muitare::server::cli {
namespace {

bool parse_number(const std::string& text, double lo, double hi, double& out) {
  if (text.empty()) return false;
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (end != text.c_str() + text.size() || !std::isfinite(v) || v < lo || v > hi) return false;
  out = v;
  return true;
}

}  // namespace

const char* server_usage() {
  return "usage: muitare-server --bus socketcan:IF|bus:NAME [--strategy mui-tare|mtare|trust|smmr|tare]\n"
         "                      [--out DIR] [--name NAME] [--duration-s S] [--ground-truth FILE]\n"
         "                      [--ground-truth-wait-s S] [--progress auto|off] [--wait-bus-s S] [--can fd|classic]\n"
         "                      [--bitrate NOMINAL[:DATA]] [--seed S]\n"
         "  Runs the exploration server on a CAN bus in real time until SIGINT/SIGTERM or --duration-s,\n"
         "  then writes the run report to DIR/NAME (summary.json, timeline.csv, plots, map.ply, map.pcd).\n"
         "  --ground-truth FILE: muitare-sim hil's ground truth, read at shutdown (explored volume, merge\n"
         "  errors, distances), waiting up to --ground-truth-wait-s (5) for it to appear. --bitrate only scales the\n"
         "  bus-load figure (default 1000000:5000000).\n";
}

ParseOutcome parse_server_options(int argc, const char* const* argv) {
  ServerProcessOptions o;
  auto fail = [](std::string why) { return ParseOutcome{std::nullopt, std::move(why)}; };
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "-h" || a == "--help") return ParseOutcome{std::nullopt, ""};
    if (i + 1 >= argc) return fail("option " + a + " is unknown or needs a value");
    const std::string v = argv[++i];
    double x = 0;
    if (a == "--bus") {
      bus::BusAddress parsed;
      bus::ErrorText e;
      if (bus::parse_bus_address(v, parsed, &e) != Status::kOk) return fail(std::string("--bus: ") + e.c_str());
      if (parsed.kind == bus::BusKind::kMem) return fail("--bus: mem: exists only inside one program; use socketcan:IF or bus:NAME");
      o.bus = v;
    } else if (a == "--strategy") {
      auto s = parse_strategy(v);
      if (!s) return fail("--strategy: unknown '" + v + "' (mui-tare, mtare, trust, smmr, tare)");
      o.strategy = *s;
    } else if (a == "--out") {
      if (v.empty()) return fail("--out: empty folder");
      o.out_dir = v;
    } else if (a == "--name") {
      if (v.empty() || v.find('/') != std::string::npos || v == "." || v == "..")
        return fail("--name: a folder name without '/'");
      o.name = v;
    } else if (a == "--duration-s") {
      if (!parse_number(v, 0, 86400.0 * 365, x)) return fail("--duration-s: seconds >= 0");
      o.duration_s = x;
    } else if (a == "--ground-truth") {
      if (v.empty()) return fail("--ground-truth: empty path");
      o.ground_truth = v;
    } else if (a == "--ground-truth-wait-s") {
      if (!parse_number(v, 0, 600, x)) return fail("--ground-truth-wait-s: 0..600 seconds");
      o.ground_truth_wait_s = x;
    } else if (a == "--progress") {
      if (v == "auto") o.progress = ServerProcessOptions::Progress::kAuto;
      else if (v == "off") o.progress = ServerProcessOptions::Progress::kOff;
      else return fail("--progress: auto or off");
    } else if (a == "--wait-bus-s") {
      if (!parse_number(v, 0, 3600, x)) return fail("--wait-bus-s: 0..3600 seconds");
      o.wait_bus_s = x;
    } else if (a == "--can") {
      if (v == "fd") o.classic_can = false;
      else if (v == "classic") o.classic_can = true;
      else return fail("--can: fd or classic");
    } else if (a == "--bitrate") {
      const auto colon = v.find(':');
      double nominal = 0, data = 0;
      if (!parse_number(v.substr(0, colon), 10000, 1000000, nominal))
        return fail("--bitrate: NOMINAL[:DATA], nominal 10000..1000000 bit/s");
      data = nominal;
      if (colon != std::string::npos && !parse_number(v.substr(colon + 1), nominal, 12000000, data))
        return fail("--bitrate: DATA between the nominal rate and 12000000 bit/s");
      o.nominal_bps = static_cast<uint32_t>(nominal);
      o.data_bps = static_cast<uint32_t>(data);
    } else if (a == "--seed") {
      if (!parse_number(v, 0, 4294967295.0, x) || x != std::floor(x)) return fail("--seed: a whole number");
      o.seed = static_cast<uint64_t>(x);
    } else {
      return fail("unknown option " + a);
    }
  }
  if (o.bus.empty()) return fail("--bus is required");
  return ParseOutcome{o, ""};
}

}  // namespace muitare::server::cli
