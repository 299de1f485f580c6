#pragma once
// Where pure code (the input gates, the nodes in common/node) says what it
// did, without a logging library: the service shell adapts it to its logger,
// a unit test records the lines. Implementations must not throw.

#include <string>

namespace mao::safety {

class LogSink {
 public:
  virtual ~LogSink() = default;
  virtual void info(const std::string& line) = 0;
  virtual void warn(const std::string& line) = 0;
};

// Shortest text that reads back as `v` ("0.015", "1", "inf"), as a service
// log prints a double.
std::string shortest(double v);

}  // namespace mao::safety
