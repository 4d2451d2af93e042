// The final stream's source and state over time (eval/odometry_timeline.h).
#include "msvio/eval/odometry_timeline.h"

#include <algorithm>
#include <fstream>
#include <sstream>

namespace msvio::eval {

const std::vector<std::string>& odometrySourceNames() {
  static const std::vector<std::string> names = {"primary", "aux"};
  return names;
}

const std::vector<std::string>& odometryStateNames() {
  static const std::vector<std::string> names = {"rest", "non-ideal", "nominal", "pre-rest", "pre-nonideal"};
  return names;
}

Result<OdometryTimeline> readOdometryTimeline(const std::string& path) {
  std::ifstream in(path);
  if (!in) return Status::Errorf("{}: cannot open", path);
  OdometryTimeline tl;
  tl.path = path;
  auto known = [](const std::vector<std::string>& names, const std::string& v) {
    return std::find(names.begin(), names.end(), v) != names.end();
  };
  int line_no = 0;
  for (std::string line; std::getline(in, line);) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) f.push_back(c);
    if (f.size() != 14) {
      return Status::Errorf("{}:{}: {} columns, expected 14 (t, p, q, v, source, state, segment)", path, line_no,
                            f.size());
    }
    Timestamp t = 0;
    try {
      size_t used = 0;
      t = std::stoll(f[0], &used);
      if (used != f[0].size()) throw std::invalid_argument(f[0]);
    } catch (const std::exception&) {
      return Status::Errorf("{}:{}: time '{}' is not an integer [ns]", path, line_no, f[0]);
    }
    if (!tl.t_ns.empty() && t <= tl.t_ns.back()) {
      return Status::Errorf("{}:{}: time {} ns is not after the previous row's", path, line_no, t);
    }
    if (!known(odometrySourceNames(), f[11])) {
      return Status::Errorf("{}:{}: unknown source '{}' (primary, aux)", path, line_no, f[11]);
    }
    if (!known(odometryStateNames(), f[12]) && f[12] != "-") {
      return Status::Errorf("{}:{}: unknown state '{}'", path, line_no, f[12]);
    }
    if (!tl.source.empty() && tl.source.back() != f[11]) tl.switches.push_back({t, tl.source.back(), f[11]});
    tl.t_ns.push_back(t);
    tl.source.push_back(f[11]);
    tl.state.push_back(f[12]);
  }
  if (tl.t_ns.empty()) return Status::Errorf("{}: no rows", path);
  return tl;
}

}  // namespace msvio::eval
