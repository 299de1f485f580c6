#pragma once
// The simulated drive's mechanics kept across actuator restarts
// (--sim-state-file): a real drive holds its position when the actuator
// process dies, so the simulated one must too, or a restart would move the
// simulated subreflector to 0 at once. One line "p1 .. pn ; t1 .. tn"
// (profile unit), written whole (temporary file, then rename), so a kill -9
// mid-write leaves the previous state.

#include <Eigen/Dense>
#include <string>

namespace mao::node {

// Reads the state of n axes into position / target. Returns "" on success,
// else the reason (no file, a bad line, the wrong number of axes).
std::string load_simulated_drive_state(const std::string& path, Eigen::Index n, Eigen::VectorXd& position,
                                       Eigen::VectorXd& target);
// Writes it; returns "" or the reason.
std::string save_simulated_drive_state(const std::string& path, const Eigen::VectorXd& position,
                                       const Eigen::VectorXd& target);

}  // namespace mao::node
