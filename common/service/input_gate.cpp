#include "service/input_gate.hpp"

namespace mao::service {

void SpdlogSink::info(const std::string& line) { log_.info("{}", line); }
void SpdlogSink::warn(const std::string& line) { log_.warn("{}", line); }

}  // namespace mao::service
