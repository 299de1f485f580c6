#include "vdif_tool.hpp"

#include <CLI/CLI.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/signal_set.hpp>
#include <boost/asio/steady_timer.hpp>
#include <chrono>
#include <cmath>
#include <csignal>
#include <fstream>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "cli/number_option.hpp"
#include "cli/parse.hpp"
#include "correlator/record_file.hpp"
#include "correlator/synthesizer.hpp"
#include "correlator/utc_time.hpp"
#include "correlator_net/udp.hpp"

namespace mao::vdif_tool {

namespace {

namespace corr = mao::correlator;
namespace net = mao::correlator_net;

// Bad input (exit 2), as opposed to a runtime failure (exit 1).
struct InputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

std::int64_t now_utc_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

std::vector<std::string> split(const std::string& text, char sep) {
  std::vector<std::string> parts;
  std::string part;
  std::istringstream in(text);
  while (std::getline(in, part, sep)) parts.push_back(part);
  if (!text.empty() && text.back() == sep) parts.emplace_back();
  return parts;
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return {};
  return s.substr(b, s.find_last_not_of(" \t\r") - b + 1);
}

bool parse_double(const std::string& text, double& v) {
  const std::string t = trim(text);
  if (t.empty()) return false;
  char* end = nullptr;
  v = std::strtod(t.c_str(), &end);
  return *end == '\0' && std::isfinite(v);
}

std::size_t feed_index(const std::string& name, const std::vector<std::string>& feeds) {
  for (std::size_t i = 0; i < feeds.size(); ++i)
    if (feeds[i] == name) return i;
  std::string known;
  for (const auto& f : feeds) known += (known.empty() ? "" : ",") + f;
  throw std::invalid_argument("unknown feed '" + name + "' (feeds: " + known + ")");
}

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError("cannot read '" + path + "'");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// --- record ---------------------------------------------------------------

int record(const std::string& listen, const std::optional<std::string>& group, const std::string& iface,
           const std::string& out_path, std::optional<double> duration_s, std::ostream& out) {
  net::ListenConfig cfg;
  std::tie(cfg.address, cfg.port) = net::parse_host_port(listen);
  cfg.group = group;
  cfg.interface_address = iface;
  std::ofstream file(out_path, std::ios::binary | std::ios::trunc);
  if (!file) throw std::runtime_error("cannot write '" + out_path + "'");
  corr::write_record_magic(file);
  boost::asio::io_context io;
  std::uint64_t count = 0, bytes = 0;
  net::DatagramListener listener(io, cfg, [&](const std::uint8_t* data, std::size_t size) {
    corr::write_record(file, now_utc_ns(), data, static_cast<std::uint32_t>(size));
    ++count;
    bytes += size;
  });
  const auto local = listener.local_endpoint();
  out << "listening on " << local.address().to_string() << ":" << local.port() << std::endl;
  boost::asio::signal_set signals(io, SIGINT, SIGTERM);
  signals.async_wait([&](const boost::system::error_code& ec, int) {
    if (!ec) io.stop();
  });
  boost::asio::steady_timer timer(io);
  if (duration_s) {
    timer.expires_after(cli::to_duration<std::chrono::nanoseconds>(*duration_s, "--duration"));
    timer.async_wait([&](const boost::system::error_code& ec) {
      if (!ec) io.stop();
    });
  }
  const auto start = std::chrono::steady_clock::now();
  listener.start();
  io.run();
  listener.stop();
  file.flush();
  if (!file) throw std::runtime_error("writing '" + out_path + "' failed");
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  out << "recorded " << count << " datagrams (" << bytes << " bytes) in " << elapsed << " s to " << out_path
      << std::endl;
  return 0;
}

// --- replay ---------------------------------------------------------------

int replay(const std::string& path, const std::string& to, double speed, bool allow_remote, std::ostream& out) {
  std::ifstream file(path, std::ios::binary);
  if (!file) throw InputError("cannot read '" + path + "'");
  std::optional<corr::RecordReader> reader;
  try {
    reader.emplace(file);
  } catch (const std::runtime_error& e) {
    throw InputError("'" + path + "': " + e.what());
  }
  const auto [host, port] = net::parse_host_port(to);
  boost::asio::io_context io;
  net::DatagramSender sender(io, host, port, allow_remote);
  corr::Record r;
  std::optional<std::int64_t> first_ns;
  const auto start = std::chrono::steady_clock::now();
  std::uint64_t count = 0;
  for (;;) {
    const auto next = reader->next(r);
    if (next == corr::RecordReader::Next::kEnd) break;
    if (next == corr::RecordReader::Next::kTruncated) {
      out << "note: '" << path << "' ends in a partial record (ignored)\n";
      break;
    }
    if (next == corr::RecordReader::Next::kBadLength) {
      throw InputError("'" + path + "': record " + std::to_string(count + 1) + " has a length above 65535: corrupt file");
    }
    if (!first_ns) first_ns = r.receive_time_ns;
    const double offset_s = static_cast<double>(r.receive_time_ns - *first_ns) * 1e-9 / speed;
    if (offset_s > 0) {
      std::this_thread::sleep_until(start + std::chrono::nanoseconds(static_cast<std::int64_t>(offset_s * 1e9)));
    }
    if (!sender.send(r.bytes.data(), r.bytes.size())) throw std::runtime_error("send to " + to + " failed: " + sender.error());
    ++count;
  }
  out << "replayed " << count << " datagrams to " << to << std::endl;
  return 0;
}

// --- emulate --------------------------------------------------------------

struct EmulateOptions {
  std::string to;
  std::string pattern = "c t r b l";
  std::string feeds = "c,t,r,b,l";
  std::uint32_t integration_ms = 10;
  std::optional<std::string> epl;
  std::optional<std::string> epl_csv;
  double snr = 100.0;
  std::uint64_t seed = 1;
  double duration_s = 10.0;
  std::uint32_t thread_id = 0;
  std::int64_t feed_origin_ns = 0;
  bool allow_remote = false;
  // Fault: after the spectrum `glitch_at_s` into the stream, one more spectrum
  // like it stamped `glitch_ahead_s` later (a corrupt or replayed time).
  std::optional<double> glitch_at_s;
  double glitch_ahead_s = 1000.0;
};

volatile std::sig_atomic_t g_stop = 0;
extern "C" void on_signal(int) { g_stop = 1; }

int emulate(const EmulateOptions& o, std::ostream& out) {
  const std::vector<std::string> feeds = split(o.feeds, ',');
  corr::SynthesizerConfig sc;
  sc.feed_names = feeds;
  sc.pattern = o.pattern;
  sc.feed_origin_ns = o.feed_origin_ns;
  sc.integration_ms = o.integration_ms;
  sc.thread_id = o.thread_id;
  sc.snr = o.snr;
  sc.seed = o.seed;
  std::optional<corr::Synthesizer> synth;
  EplSeries series;
  try {
    synth.emplace(sc);
    if (o.epl && o.epl_csv) throw std::invalid_argument("give --epl or --epl-csv, not both");
    if (o.epl_csv) {
      series = EplSeries::parse_csv(slurp(*o.epl_csv), feeds, *o.epl_csv);
    } else {
      series = EplSeries::constant(o.epl ? parse_epl_list(*o.epl, feeds) : std::vector<double>(feeds.size(), 0.0));
    }
  } catch (const std::invalid_argument& e) {
    throw InputError(e.what());
  }
  const auto [host, port] = net::parse_host_port(o.to);
  boost::asio::io_context io;
  net::DatagramSender sender(io, host, port, o.allow_remote);
  const std::int64_t T = synth->integration_ns();
  const std::int64_t glitch_ahead = std::llround(o.glitch_ahead_s * 1e9 / static_cast<double>(T)) * T;
  if (o.glitch_at_s && (glitch_ahead == 0 || !std::isfinite(o.glitch_ahead_s))) {
    throw InputError("--glitch-ahead " + std::to_string(o.glitch_ahead_s) + ": must be at least one integration");
  }
  bool glitched = false;
  // First sample: the integration boundary after now; the wall clock is used as UTC.
  const std::int64_t t0 = (corr::floor_div(now_utc_ns(), T) + 1) * T;
  const auto count = static_cast<std::int64_t>(std::llround(o.duration_s * 1e9 / static_cast<double>(T)));
  std::vector<std::uint8_t> frames(corr::kSpectrumFrameBytes);
  std::vector<double> epl(feeds.size());
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  out << "emulating " << count << " spectra from " << t0 << " ns UTC to " << o.to << std::endl;
  const auto steady0 = std::chrono::steady_clock::now();
  const std::int64_t wall0 = now_utc_ns();
  std::int64_t sent = 0;
  for (std::int64_t j = 0; j < count && !g_stop; ++j) {
    const std::int64_t t = t0 + j * T;
    series.at(static_cast<double>(t - t0) * 1e-9, epl);
    if (!synth->spectrum_frames(t, epl, frames.data())) throw std::runtime_error("time not representable in VDIF");
    // Sent when the integration ends, on the steady clock.
    std::this_thread::sleep_until(steady0 + std::chrono::nanoseconds(t + T - wall0));
    for (int b = 0; b < corr::kBlocksPerSpectrum; ++b) {
      if (!sender.send(frames.data() + b * corr::kFrameBytes, corr::kFrameBytes)) {
        throw std::runtime_error("send to " + o.to + " failed: " + sender.error());
      }
    }
    ++sent;
    if (o.glitch_at_s && !glitched && static_cast<double>(t - t0) * 1e-9 >= *o.glitch_at_s) {
      glitched = true;
      if (!synth->spectrum_frames(t + glitch_ahead, epl, frames.data())) throw std::runtime_error("glitch time not representable in VDIF");
      for (int b = 0; b < corr::kBlocksPerSpectrum; ++b) {
        if (!sender.send(frames.data() + b * corr::kFrameBytes, corr::kFrameBytes)) {
          throw std::runtime_error("send to " + o.to + " failed: " + sender.error());
        }
      }
      out << "glitch: spectrum " << t << " ns sent again stamped " << t + glitch_ahead << " ns" << std::endl;
    }
  }
  out << "sent " << sent << " spectra (" << sent * corr::kBlocksPerSpectrum << " datagrams)" << std::endl;
  return 0;
}

}  // namespace

std::vector<double> parse_epl_list(const std::string& text, const std::vector<std::string>& feeds) {
  std::vector<double> epl(feeds.size(), 0.0);
  std::vector<bool> seen(feeds.size(), false);
  for (const std::string& raw : split(text, ',')) {
    const std::string item = trim(raw);
    const auto eq = item.find('=');
    if (eq == std::string::npos) throw std::invalid_argument("--epl entry '" + item + "' is not FEED=METRES");
    const std::size_t i = feed_index(trim(item.substr(0, eq)), feeds);
    double v = 0.0;
    if (!parse_double(item.substr(eq + 1), v)) {
      throw std::invalid_argument("--epl entry '" + item + "': '" + item.substr(eq + 1) + "' is not a finite number (metres)");
    }
    if (seen[i]) throw std::invalid_argument("--epl names feed '" + feeds[i] + "' twice");
    seen[i] = true;
    epl[i] = v;
  }
  return epl;
}

EplSeries EplSeries::constant(std::vector<double> epl) {
  EplSeries s;
  s.times_.push_back(0.0);
  s.values_.push_back(std::move(epl));
  return s;
}

EplSeries EplSeries::parse_csv(const std::string& text, const std::vector<std::string>& feeds, const std::string& source) {
  EplSeries s;
  std::istringstream in(text);
  std::string line;
  int number = 0;
  std::vector<std::size_t> columns;  // feed index per column after time_s
  bool have_header = false;
  const auto fail = [&](const std::string& why) {
    throw std::invalid_argument(source + ":" + std::to_string(number) + ": " + why);
  };
  while (std::getline(in, line)) {
    ++number;
    if (trim(line).empty() || trim(line)[0] == '#') continue;
    const auto cells = split(line, ',');
    if (!have_header) {
      if (trim(cells[0]) != "time_s") fail("the header must start with time_s, got '" + trim(cells[0]) + "'");
      if (cells.size() < 2) fail("the header names no feed");
      for (std::size_t c = 1; c < cells.size(); ++c) {
        try {
          columns.push_back(feed_index(trim(cells[c]), feeds));
        } catch (const std::invalid_argument& e) {
          fail(e.what());
        }
      }
      have_header = true;
      continue;
    }
    if (cells.size() != columns.size() + 1) {
      fail("expected " + std::to_string(columns.size() + 1) + " values, got " + std::to_string(cells.size()));
    }
    double t = 0.0;
    if (!parse_double(cells[0], t)) fail("time_s '" + trim(cells[0]) + "' is not a finite number");
    if (!s.times_.empty() && t <= s.times_.back()) fail("time_s " + trim(cells[0]) + " does not increase");
    std::vector<double> row(feeds.size(), 0.0);
    for (std::size_t c = 0; c < columns.size(); ++c) {
      if (!parse_double(cells[c + 1], row[columns[c]])) {
        fail("EPL '" + trim(cells[c + 1]) + "' for feed " + feeds[columns[c]] + " is not a finite number (metres)");
      }
    }
    s.times_.push_back(t);
    s.values_.push_back(std::move(row));
  }
  if (!have_header) throw std::invalid_argument(source + ": empty (expected a header time_s,<feed>,...)");
  if (s.times_.empty()) throw std::invalid_argument(source + ": no data rows after the header");
  return s;
}

void EplSeries::at(double t_s, std::vector<double>& epl) const {
  if (times_.empty()) {
    std::fill(epl.begin(), epl.end(), 0.0);
    return;
  }
  std::size_t i = 0;
  while (i + 1 < times_.size() && times_[i + 1] <= t_s) ++i;
  if (i + 1 == times_.size() || t_s <= times_[i]) {
    epl = values_[i];
    return;
  }
  const double w = (t_s - times_[i]) / (times_[i + 1] - times_[i]);
  for (std::size_t k = 0; k < epl.size(); ++k) epl[k] = (1.0 - w) * values_[i][k] + w * values_[i + 1][k];
}

int run_mao_vdif(int argc, const char* const* argv, std::ostream& out, std::ostream& err) {
  CLI::App app{"mao-vdif: record, replay and emulate the correlator's VDIF stream (UDP)"};
  app.require_subcommand(1);

  std::string listen, out_path, iface = "0.0.0.0";
  std::optional<std::string> group;
  std::optional<double> record_duration;
  auto* rec = app.add_subcommand("record", "write received datagrams to a file");
  rec->add_option("--listen", listen, "ADDRESS:PORT to bind (port 0: any free port)")->required();
  rec->add_option("--group", group, "multicast group to join");
  rec->add_option("--interface", iface, "interface address for the multicast join")->capture_default_str();
  rec->add_option("--out", out_path, "recording file")->required();
  cli::number_option(*rec, "--duration", record_duration, "record this long (default: until SIGINT/SIGTERM)",
                     {.min = 1e-3, .max = cli::kMaxSeconds, .unit = "s"});

  std::string replay_path, replay_to;
  double speed = 1.0;
  bool replay_remote = false;
  auto* rep = app.add_subcommand("replay", "send a recording at its recorded pace");
  rep->add_option("file", replay_path, "recording file")->required();
  rep->add_option("--to", replay_to, "destination ADDRESS:PORT")->required();
  cli::number_option(*rep, "--speed", speed, "pace factor (2 = twice as fast)", {.min = 1e-3, .max = 1e3})->capture_default_str();
  rep->add_flag("--allow-remote", replay_remote, "allow a non-loopback destination");

  EmulateOptions em;
  auto* emu = app.add_subcommand("emulate", "the correlator emulator: spectra of given EPLs in real time");
  emu->add_option("--to", em.to, "destination ADDRESS:PORT")->required();
  emu->add_option("--pattern", em.pattern, "feed pattern ('x' = skip)")->capture_default_str();
  emu->add_option("--feeds", em.feeds, "feed names, comma-separated")->capture_default_str();
  cli::number_option(*emu, "--integration-ms", em.integration_ms, "integration length, 5 or 10", {.min = 5, .max = 10, .unit = "ms"})
      ->check(CLI::IsMember({5, 10}))->capture_default_str();
  emu->add_option("--epl", em.epl, "constant EPLs, e.g. c=0.001,t=-0.002 (metres; others 0)");
  emu->add_option("--epl-csv", em.epl_csv, "EPL time series: header time_s,<feed>,...; rows in seconds and metres");
  cli::number_option(*emu, "--snr", em.snr, "signal-to-noise per channel per spectrum", {.min = 1e-6, .max = 1e9})->capture_default_str();
  cli::number_option(*emu, "--seed", em.seed, "noise seed", {.min = 0, .max = cli::kMaxSeed})->capture_default_str();
  cli::number_option(*emu, "--duration", em.duration_s, "emulate this long", {.min = 1e-3, .max = cli::kMaxSeconds, .unit = "s"})->capture_default_str();
  cli::number_option(*emu, "--thread-id", em.thread_id, "VDIF thread id", {.min = 0, .max = 1023})->capture_default_str();
  cli::number_option(*emu, "--feed-origin-ns", em.feed_origin_ns, "UTC where the pattern's first step begins",
                     {.min = 0, .max = 4e18, .unit = "ns", .zero = "1970-01-01T00:00:00Z"})->capture_default_str();
  emu->add_flag("--allow-remote", em.allow_remote, "allow a non-loopback destination");
  cli::number_option(*emu, "--glitch-at", em.glitch_at_s, "fault: after the spectrum this far in, send one like it stamped --glitch-ahead later",
                     {.min = 0, .max = cli::kMaxSeconds, .unit = "s", .zero = "after the first spectrum"});
  cli::number_option(*emu, "--glitch-ahead", em.glitch_ahead_s, "fault: how far ahead the glitch is stamped (at least one integration)",
                     {.min = -cli::kMaxSeconds, .max = cli::kMaxSeconds, .unit = "s"})->capture_default_str();

  if (const auto code = cli::parse_or_exit(app, argc, argv, "mao-vdif", out, err)) return *code;
  try {
    if (*rec) return record(listen, group, iface, out_path, record_duration, out);
    if (*rep) return replay(replay_path, replay_to, speed, replay_remote, out);
    return emulate(em, out);
  } catch (const InputError& e) {
    err << "mao-vdif: " << e.what() << "\n";
    return 2;
  } catch (const std::invalid_argument& e) {
    err << "mao-vdif: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    err << "mao-vdif: " << e.what() << "\n";
    return 1;
  }
}

}  // namespace mao::vdif_tool
