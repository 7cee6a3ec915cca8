#include "tools/merge-replay/truth.hpp"

#include <nlohmann/json.hpp>

namespace muitare::tools {

std::optional<ReplayTruth> parse_replay_truth(const std::string& text, std::string* error) {
  auto fail = [&](const std::string& why) -> std::optional<ReplayTruth> {
    if (error != nullptr) *error = why;
    return std::nullopt;
  };
  const nlohmann::json j = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded() || !j.is_object()) return fail("not a JSON object");
  if (!j.contains("robots") || !j["robots"].is_array()) return fail("no robots array");
  ReplayTruth out;
  for (const auto& r : j["robots"]) {
    if (!r.is_object() || !r.contains("node") || !r["node"].is_number_integer() || !r.contains("start") ||
        !r["start"].is_object()) {
      return fail("a robot without node or start");
    }
    const auto& s = r["start"];
    for (const char* k : {"x", "y", "z", "yaw"}) {
      if (!s.contains(k) || !s[k].is_number()) return fail(std::string("start without a number '") + k + "'");
    }
    const int node = r["node"].get<int>();
    if (node < 1 || node > 255) return fail("node out of range");
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::AngleAxisd(s["yaw"].get<double>(), Eigen::Vector3d::UnitZ()).toRotationMatrix();
    T.translation() = Eigen::Vector3d(s["x"].get<double>(), s["y"].get<double>(), s["z"].get<double>());
    if (!T.matrix().allFinite()) return fail("non-finite start");
    out.T_W_A[static_cast<server::AgentId>(node)] = T;
  }
  return out;
}

}  // namespace muitare::tools
