#include "node/simulated_drive_file.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <vector>

namespace mao::node {

std::string load_simulated_drive_state(const std::string& path, Eigen::Index n, Eigen::VectorXd& position,
                                       Eigen::VectorXd& target) {
  std::ifstream in(path);
  if (!in) return "no simulated drive state in " + path;
  std::string line;
  std::getline(in, line);
  const auto bar = line.find(';');
  if (bar == std::string::npos) return path + ": expected \"p1 .. pn ; t1 .. tn\", got \"" + line + "\"";
  const auto parse = [](const std::string& text) {
    std::vector<double> v;
    std::istringstream s(text);
    double x = 0.0;
    while (s >> x) v.push_back(x);
    return v;
  };
  const auto p = parse(line.substr(0, bar)), t = parse(line.substr(bar + 1));
  if (static_cast<Eigen::Index>(p.size()) != n || static_cast<Eigen::Index>(t.size()) != n) {
    return path + ": " + std::to_string(p.size()) + " positions and " + std::to_string(t.size()) + " targets, expected " +
           std::to_string(n) + " each";
  }
  for (const double x : p) {
    if (!std::isfinite(x)) return path + ": a position is not finite";
  }
  for (const double x : t) {
    if (!std::isfinite(x)) return path + ": a target is not finite";
  }
  position = Eigen::Map<const Eigen::VectorXd>(p.data(), n);
  target = Eigen::Map<const Eigen::VectorXd>(t.data(), n);
  return {};
}

std::string save_simulated_drive_state(const std::string& path, const Eigen::VectorXd& position,
                                       const Eigen::VectorXd& target) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::trunc);
    if (!out) return "cannot write " + tmp;
    out.precision(17);
    for (Eigen::Index i = 0; i < position.size(); ++i) out << (i ? " " : "") << position(i);
    out << " ;";
    for (Eigen::Index i = 0; i < target.size(); ++i) out << " " << target(i);
    out << "\n";
    if (!out.flush()) return "cannot write " + tmp;
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) return "cannot rename " + tmp + " to " + path;
  return {};
}

}  // namespace mao::node
