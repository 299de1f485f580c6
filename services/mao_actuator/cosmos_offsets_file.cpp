#include "services/mao_actuator/cosmos_offsets_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

namespace mao::services {

namespace {

std::string trimmed(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return {};
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

std::string errno_text(const std::string& what, const std::string& path) {
  return what + " " + path + ": " + std::strerror(errno);
}

// Writes all of text to fd; false (errno set) on failure.
bool write_all(int fd, const std::string& text) {
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    done += static_cast<std::size_t>(n);
  }
  return true;
}

}  // namespace

std::string format_cosmos_offsets(const std::string& telescope, const CosmosOffsets& o) {
  char x[64], z[64];
  std::snprintf(x, sizeof x, "%.4f", o.x_mm);
  std::snprintf(z, sizeof z, "%.4f", o.z_mm);
  std::ostringstream s;
  s << "# mao-actuator: the offsets COSMOS last confirmed (pushsub replies \"set x\" / \"set z\", or an\n"
    << "# operator's confirm-offsets), mm. Written atomically on every confirmation, read at start.\n"
    << "# Remove it only if COSMOS's offsets are known otherwise; then confirm them (maoctl confirm-offsets).\n"
    << "telescope = " << telescope << "\n"
    << "x_mm = " << x << "\n"
    << "z_mm = " << z << "\n";
  return s.str();
}

CosmosOffsets parse_cosmos_offsets(const std::string& text, const std::string& telescope) {
  std::map<std::string, std::pair<std::string, int>> values;  // key -> (value, line)
  std::istringstream in(text);
  int line_number = 0;
  for (std::string line; std::getline(in, line);) {
    ++line_number;
    const std::string t = trimmed(line);
    if (t.empty() || t[0] == '#') continue;
    const auto eq = t.find('=');
    const std::string at = "line " + std::to_string(line_number) + ": ";
    if (eq == std::string::npos) throw std::invalid_argument(at + "expected key = value, got \"" + t + "\"");
    const std::string key = trimmed(t.substr(0, eq));
    const std::string value = trimmed(t.substr(eq + 1));
    if (key != "telescope" && key != "x_mm" && key != "z_mm") {
      throw std::invalid_argument(at + "unknown key \"" + key + "\" (expected telescope, x_mm, z_mm)");
    }
    if (values.count(key) != 0) {
      throw std::invalid_argument(at + "key " + key + " repeated (first on line " +
                                  std::to_string(values[key].second) + ")");
    }
    values[key] = {value, line_number};
  }
  for (const char* key : {"telescope", "x_mm", "z_mm"}) {
    if (values.count(key) == 0) throw std::invalid_argument(std::string("missing key ") + key);
  }
  if (values["telescope"].first != telescope) {
    throw std::invalid_argument("line " + std::to_string(values["telescope"].second) + ": telescope \"" +
                                values["telescope"].first + "\", this actuator's is \"" + telescope + "\"");
  }
  const auto number = [&values](const char* key) {
    const auto& [v, line] = values[key];
    char* end = nullptr;
    const double d = v.empty() ? NAN : std::strtod(v.c_str(), &end);
    if (v.empty() || end != v.c_str() + v.size() || !std::isfinite(d)) {
      throw std::invalid_argument("line " + std::to_string(line) + ": " + key + " \"" + v +
                                  "\" is not a finite number");
    }
    return d;
  };
  return CosmosOffsets{number("x_mm"), number("z_mm")};
}

RestoredOffsets read_cosmos_offsets(const std::string& path, const std::string& telescope) {
  RestoredOffsets r;
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (!std::filesystem::exists(status)) {
    r.missing = !ec || ec == std::errc::no_such_file_or_directory;
    r.problem = r.missing ? "no state file " + path : "state file " + path + ": " + ec.message();
    return r;
  }
  if (!std::filesystem::is_regular_file(status)) {
    r.problem = "state file " + path + ": not a regular file";
    return r;
  }
  std::ifstream in(path);
  if (!in) {
    r.problem = errno_text("state file cannot be read:", path);
    return r;
  }
  std::stringstream text;
  text << in.rdbuf();
  if (in.bad()) {
    r.problem = errno_text("state file cannot be read:", path);
    return r;
  }
  try {
    r.offsets = parse_cosmos_offsets(text.str(), telescope);
  } catch (const std::invalid_argument& e) {
    r.problem = "state file " + path + " is corrupt: " + e.what();
  }
  return r;
}

std::string write_cosmos_offsets(const std::string& path, const std::string& telescope, const CosmosOffsets& o) {
  const std::string tmp = path + ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return errno_text("state file not written: cannot create", tmp);
  if (!write_all(fd, format_cosmos_offsets(telescope, o)) || ::fsync(fd) != 0) {
    const std::string why = errno_text("state file not written:", tmp);
    ::close(fd);
    ::unlink(tmp.c_str());
    return why;
  }
  if (::close(fd) != 0) {
    const std::string why = errno_text("state file not written: close", tmp);
    ::unlink(tmp.c_str());
    return why;
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string why = errno_text("state file not written: rename " + tmp + " to", path);
    ::unlink(tmp.c_str());
    return why;
  }
  // The rename is durable once the directory is.
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  const std::string dir = parent.empty() ? std::filesystem::path(".").string() : parent.string();
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd < 0) return errno_text("state file written but its directory not synced: open", dir);
  const bool synced = ::fsync(dfd) == 0;
  const std::string why = synced ? std::string() : errno_text("state file written but its directory not synced:", dir);
  ::close(dfd);
  return why;
}

}  // namespace mao::services
