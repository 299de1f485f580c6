#include "report/gnuplot.hpp"

#include <cstdlib>
#include <stdexcept>
#include <string>
#include <sys/wait.h>

namespace mao::report {

namespace {
std::string quoted(const std::string& s) {
  std::string out = "'";
  for (char c : s) {
    if (c == '\'') {
      out += "'\\''";
    } else {
      out += c;
    }
  }
  return out + "'";
}
}  // namespace

bool gnuplot_available() { return std::system("command -v gnuplot >/dev/null 2>&1") == 0; }

void run_gnuplot(const std::filesystem::path& script) {
  if (!gnuplot_available()) {
    throw std::runtime_error("gnuplot is not installed (Debian package gnuplot-nox): cannot draw " +
                             script.string());
  }
  const auto folder = script.parent_path().empty() ? std::filesystem::path(".") : script.parent_path();
  const std::string command =
      "cd " + quoted(folder.string()) + " && gnuplot " + quoted(script.filename().string());
  const int status = std::system(command.c_str());
  if (status != 0) {
    const int code = WIFEXITED(status) ? WEXITSTATUS(status) : status;
    throw std::runtime_error("gnuplot failed (exit status " + std::to_string(code) + ") on " +
                             script.string());
  }
}

}  // namespace mao::report
