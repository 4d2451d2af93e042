// Selected versus ignored features per keyframe (eval/selection_features.h).
#include "msvio/eval/selection_features.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

namespace msvio::eval {

Result<SelectionFeatures> readSelectionFeatures(const std::string& path) {
  std::ifstream in(path);
  if (!in) return Status::Errorf("{}: cannot open", path);
  SelectionFeatures sf;
  sf.path = path;
  int line_no = 0;
  for (std::string line; std::getline(in, line);) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) f.push_back(c);
    if (f.size() != 6) {
      return Status::Errorf("{}:{}: {} columns, expected 6 (t, camera, id, u, v, selected)", path, line_no, f.size());
    }
    Timestamp t = 0;
    int cam = 0;
    double u = 0.0, v = 0.0;
    try {
      size_t used = 0;
      t = std::stoll(f[0], &used);
      if (used != f[0].size()) throw std::invalid_argument(f[0]);
      cam = std::stoi(f[1], &used);
      if (used != f[1].size()) throw std::invalid_argument(f[1]);
      u = std::stod(f[3], &used);
      if (used != f[3].size()) throw std::invalid_argument(f[3]);
      v = std::stod(f[4], &used);
      if (used != f[4].size()) throw std::invalid_argument(f[4]);
    } catch (const std::exception&) {
      return Status::Errorf("{}:{}: time, camera, u and v must be numbers", path, line_no);
    }
    if (cam < 0) return Status::Errorf("{}:{}: camera {} is negative", path, line_no, cam);
    if (f[5] != "0" && f[5] != "1") return Status::Errorf("{}:{}: selected '{}' is not 0 or 1", path, line_no, f[5]);
    if (!std::isfinite(u) || !std::isfinite(v)) return Status::Errorf("{}:{}: u, v not finite", path, line_no);
    if (sf.keyframes.empty() || sf.keyframes.back().t_ns != t) {
      if (!sf.keyframes.empty() && t < sf.keyframes.back().t_ns) {
        return Status::Errorf("{}:{}: time {} ns is before the previous row's", path, line_no, t);
      }
      sf.keyframes.push_back({t, {}});
    }
    sf.keyframes.back().features.push_back({cam, u, v, f[5] == "1"});
    sf.cameras = std::max(sf.cameras, cam + 1);
  }
  if (sf.keyframes.empty()) return Status::Errorf("{}: no rows", path);
  return sf;
}

}  // namespace msvio::eval
