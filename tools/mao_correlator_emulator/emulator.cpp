#include "emulator.hpp"

#include <CLI/CLI.hpp>

#include <chrono>
#include <cmath>
#include <csignal>
#include <map>
#include <memory>
#include <ostream>
#include <thread>
#include <utility>
#include <vector>

#include "cli/number_option.hpp"
#include "cli/parse.hpp"
#include "config/config_error.hpp"
#include "config/loader.hpp"
#include "control/homology.hpp"
#include "control/measurement_model.hpp"
#include "correlator/synthesizer.hpp"
#include "correlator/utc_time.hpp"
#include "correlator_net/udp.hpp"
#include "dds_layer/clock.hpp"
#include "dds_layer/dds_error.hpp"
#include "dds_layer/domain.hpp"
#include "dds_layer/endpoints.hpp"
#include "dds_layer/qos.hpp"
#include "dds_layer/topics.hpp"
#include "mao.h"
#include "scenario/fault_injector.hpp"
#include "service/fault_message.hpp"

namespace mao::tools {

namespace {

namespace corr = mao::correlator;
namespace dl = mao::dds_layer;

volatile std::sig_atomic_t g_stop = 0;
extern "C" void on_stop_signal(int) { g_stop = 1; }

// The world as the simulated source sees it (profile unit, radians).
struct World {
  Eigen::VectorXd p, w;
  double elevation_rad = 0.0;
  bool have_p = false, have_w = false, have_elevation = false;
  bool complete() const noexcept { return have_p && have_w && have_elevation; }
};

class Listener {
 public:
  Listener(dds_domainid_t domain, const std::string& telescope, const control::TelescopeProfile& profile)
      : metres_per_unit_(config::metres_per_unit(profile.length_unit)),
        participant_(domain, telescope),
        state_(participant_),
        elevation_(participant_),
        disturbance_(participant_),
        faults_(participant_, service::fault_qos()),
        book_({profile.radiator_names, profile.axis_names, config::metres_per_unit(profile.length_unit)}) {
    world.p = Eigen::VectorXd::Zero(profile.axis_count());
    world.w = Eigen::VectorXd::Zero(profile.radiator_count());
  }

  // Takes what arrived (non-blocking). New or changed correlator-path faults
  // (mao_fault) rebuild `injector` and are reported on `out`.
  void take(std::ostream& out) {
    bool changed = false;
    faults_.take_each([&](const mao_msg_Fault& m) {
      std::string why;
      const auto heard = book_.accept(m, &why);
      if (heard == service::FaultBook::Heard::kRefused) {
        out << "mao-correlator-emulator: mao_fault refused: " << why << std::endl;
      } else if (heard == service::FaultBook::Heard::kNew || heard == service::FaultBook::Heard::kChanged) {
        changed = true;
      }
    });
    if (changed) {
      injector = scenario::CorrelatorFaultInjector(book_.faults());
      for (const auto& f : injector.faults()) out << "mao-correlator-emulator: fault " << f.summary() << ": applied here" << std::endl;
    }
    state_.take_each([&](const mao_msg_SubreflectorState& s) {
      if (s.axis_count != world.p.size()) return;
      for (Eigen::Index i = 0; i < world.p.size(); ++i) {
        if (std::isfinite(s.p_m[i])) world.p(i) = s.p_m[i] / metres_per_unit_;
      }
      world.have_p = true;
    });
    elevation_.take_each([&](const mao_msg_Elevation& e) {
      if (std::isfinite(e.elevation_deg)) {
        world.elevation_rad = control::deg_to_rad(e.elevation_deg);
        world.have_elevation = true;
      }
    });
    disturbance_.take_each([&](const mao_msg_Disturbance& d) {
      if (d.radiator_count != world.w.size()) return;
      for (Eigen::Index i = 0; i < world.w.size(); ++i) {
        if (std::isfinite(d.w_m[i])) world.w(i) = d.w_m[i] / metres_per_unit_;
      }
      world.have_w = true;
    });
  }

  World world;
  scenario::CorrelatorFaultInjector injector;
  double scenario_time(std::int64_t now_ns) const noexcept { return book_.scenario_time(now_ns); }

 private:
  double metres_per_unit_;
  dl::Participant participant_;
  dl::Reader<mao_msg_SubreflectorState> state_;
  dl::Reader<mao_msg_Elevation> elevation_;
  dl::Reader<mao_msg_Disturbance> disturbance_;
  dl::Reader<mao_msg_Fault> faults_;
  service::FaultBook book_;
};

// Counts of what the correlator-path faults did.
struct FaultCounts {
  std::uint64_t gap = 0, lost = 0, duplicated = 0, reordered = 0, truncated = 0, garbage = 0, glitches = 0;
  std::uint64_t low_snr = 0, slipped = 0;
  std::string text() const {
    return "faults: gap " + std::to_string(gap) + " spectra, lost " + std::to_string(lost) + ", duplicated " +
           std::to_string(duplicated) + ", reordered " + std::to_string(reordered) + ", truncated " +
           std::to_string(truncated) + ", garbage " + std::to_string(garbage) + " datagrams, glitches " +
           std::to_string(glitches) + ", low-SNR " + std::to_string(low_snr) + ", slipped " + std::to_string(slipped) +
           " spectra";
  }
};

std::int64_t wall_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

int run(const CorrelatorEmulatorOptions& o, const control::TelescopeProfile& profile,
        const corr::SynthesizerConfig& sc, std::ostream& out, std::ostream& err) {
  const auto [host, port] = correlator_net::parse_host_port(o.to);
  boost::asio::io_context io;
  correlator_net::DatagramSender sender(io, host, port, o.allow_remote);
  corr::Synthesizer synth(sc);
  control::MeasurementModel model(profile.measurement_matrix, profile.homology,
                                  Eigen::VectorXd::Zero(profile.radiator_count()), o.seed);
  const double metres_per_unit = config::metres_per_unit(profile.length_unit);
  err << "mao-correlator-emulator: " << dl::configure_domain(static_cast<dds_domainid_t>(o.domain_id), o.dds_config)
      << "\n";
  Listener listener(static_cast<dds_domainid_t>(o.domain_id), o.telescope_id, profile);
  std::signal(SIGINT, on_stop_signal);
  std::signal(SIGTERM, on_stop_signal);

  out << "mao-correlator-emulator: profile '" << profile.name << "', pattern '" << o.pattern << "', "
      << o.integration_ms << " ms integrations, snr " << o.snr << ", to " << o.to
      << "; waiting for mao_state, mao_disturbance and mao_elevation" << std::endl;
  const auto wait_start = std::chrono::steady_clock::now();
  while (!g_stop && !listener.world.complete()) {
    listener.take(out);
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  if (g_stop) return 0;
  out << "mao-correlator-emulator: heard p, w and elevation after "
      << std::chrono::duration<double>(std::chrono::steady_clock::now() - wait_start).count() << " s; sending"
      << std::endl;

  const std::int64_t T = synth.integration_ns();
  std::int64_t t = (corr::floor_div(wall_ns(), T) + 1) * T;  // the next integration boundary
  const std::int64_t t_end = o.duration_s > 0.0 ? t + std::llround(o.duration_s * 1e9) : INT64_MAX;
  const auto steady0 = std::chrono::steady_clock::now();
  const std::int64_t wall0 = wall_ns();
  std::vector<std::uint8_t> frames(corr::kSpectrumFrameBytes);
  Eigen::VectorXd y(profile.radiator_count()), g(profile.radiator_count());
  std::vector<double> epl_m(static_cast<std::size_t>(profile.radiator_count()));
  std::uint64_t sent = 0, skipped = 0;
  auto next_report = std::chrono::steady_clock::now() + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                                            std::chrono::duration<double>(o.report_interval_s));
  // Correlator-path faults (mao_fault): a synthesizer per (SNR, switch slip) in use.
  FaultCounts counts;
  std::map<std::pair<double, int>, std::unique_ptr<corr::Synthesizer>> faulty_synths;
  const auto synth_for = [&](const scenario::SpectrumFaults& sf) -> corr::Synthesizer& {
    if (sf.snr == 0.0 && sf.slip_steps == 0) return synth;
    auto& slot = faulty_synths[{sf.snr, sf.slip_steps}];
    if (!slot) {
      corr::SynthesizerConfig c = sc;
      if (sf.snr > 0.0) c.snr = sf.snr;
      c.feed_origin_ns -= static_cast<std::int64_t>(sf.slip_steps) * T;  // the switch is ahead by slip steps
      slot = std::make_unique<corr::Synthesizer>(c);
    }
    return *slot;
  };
  std::vector<std::uint8_t> scratch(corr::kFrameBytes), held(corr::kFrameBytes);
  const auto send_spectrum = [&](const std::uint8_t* data, double ts) -> bool {
    bool holding = false;  // a datagram waiting to go after the next (reordered)
    std::size_t held_size = 0;
    for (int b = 0; b < corr::kBlocksPerSpectrum; ++b) {
      const std::uint8_t* frame = data + static_cast<std::size_t>(b) * corr::kFrameBytes;
      std::size_t size = corr::kFrameBytes;
      const scenario::DatagramFaults df = listener.injector.empty() ? scenario::DatagramFaults{}
                                                                    : listener.injector.datagram(ts);
      if (df.drop) {
        ++counts.lost;
        continue;
      }
      if (df.garbage || df.truncate_to > 0) {
        std::copy(frame, frame + size, scratch.begin());
        if (df.garbage) {
          listener.injector.fill_garbage(scratch.data(), size);
          ++counts.garbage;
        }
        if (df.truncate_to > 0 && df.truncate_to < size) {
          size = df.truncate_to;
          ++counts.truncated;
        }
        frame = scratch.data();
      }
      if (df.swap_with_next && !holding) {
        std::copy(frame, frame + size, held.begin());
        held_size = size;
        holding = true;
        ++counts.reordered;
        continue;
      }
      for (int copy = 0; copy < (df.duplicate ? 2 : 1); ++copy) {
        if (!sender.send(frame, size)) return false;
      }
      if (df.duplicate) ++counts.duplicated;
      if (holding) {
        if (!sender.send(held.data(), held_size)) return false;
        holding = false;
      }
    }
    return !holding || sender.send(held.data(), held_size);
  };
  while (!g_stop && t < t_end) {
    listener.take(out);
    model.measure(listener.world.p, listener.world.elevation_rad, listener.world.w, y, g);
    for (Eigen::Index i = 0; i < y.size(); ++i) epl_m[static_cast<std::size_t>(i)] = y(i) * metres_per_unit;
    const double ts = listener.scenario_time(t);  // the scenario's time of this spectrum
    const scenario::SpectrumFaults sf = listener.injector.empty() ? scenario::SpectrumFaults{} : listener.injector.spectrum(ts);
    corr::Synthesizer& s = synth_for(sf);
    if (sf.snr > 0.0) ++counts.low_snr;
    if (sf.slip_steps != 0) ++counts.slipped;
    if (!sf.gap && !s.spectrum_frames(t, epl_m, frames.data())) throw std::runtime_error("time not representable in VDIF");
    // Sent when the integration ends.
    std::this_thread::sleep_until(steady0 + std::chrono::nanoseconds(t + T - wall0));
    if (sf.gap) {
      ++counts.gap;
    } else if (!send_spectrum(frames.data(), ts)) {
      err << "mao-correlator-emulator: send to " << o.to << " failed: " << sender.error() << "\n";
      return 3;
    }
    if (sf.glitch && !sf.gap) {
      // The same spectrum again, stamped later (a corrupt or replayed time).
      const std::int64_t ahead = std::llround(sf.glitch_offset_s * 1e9 / static_cast<double>(T)) * T;
      if (ahead != 0 && s.spectrum_frames(t + ahead, epl_m, frames.data())) {
        ++counts.glitches;
        out << "mao-correlator-emulator: time glitch: spectrum " << t << " ns sent again stamped " << t + ahead << " ns"
            << std::endl;
        if (!send_spectrum(frames.data(), ts)) return 3;
      }
    }
    ++sent;
    t += T;
    // More than 50 ms behind: skip to the next boundary (lost spectra). Less
    // is caught up by sending without sleeping.
    const std::int64_t now = wall0 + std::chrono::duration_cast<std::chrono::nanoseconds>(
                                         std::chrono::steady_clock::now() - steady0).count();
    if (now > t + T + 50'000'000) {
      const std::int64_t resume = (corr::floor_div(now, T) + 1) * T;
      skipped += static_cast<std::uint64_t>((resume - t) / T);
      t = resume;
    }
    if (std::chrono::steady_clock::now() >= next_report) {
      next_report += std::chrono::duration_cast<std::chrono::steady_clock::duration>(
          std::chrono::duration<double>(o.report_interval_s));
      out << "mao-correlator-emulator: " << sent << " spectra sent, " << skipped << " skipped (late)"
          << (listener.injector.empty() ? std::string() : "; " + counts.text()) << "; EPL [m]";
      for (double e : epl_m) out << " " << e;
      out << std::endl;
    }
  }
  out << "mao-correlator-emulator: sent " << sent << " spectra (" << sent * corr::kBlocksPerSpectrum
      << " datagrams), skipped " << skipped << (listener.injector.empty() ? std::string() : "; " + counts.text())
      << std::endl;
  return 0;
}

}  // namespace

int run_correlator_emulator(int argc, const char* const* argv, std::ostream& out, std::ostream& err) {
  CLI::App app{"mao-correlator-emulator: the correlator's VDIF stream for the EPL y = M p + g_true(el) + w of the "
               "simulated world (mao_state, mao_disturbance, mao_elevation in; UDP out)"};
  CorrelatorEmulatorOptions o;
  app.add_option("--profile", o.profile, "telescope profile of the true world (name or .toml)")->capture_default_str();
  app.add_option("--telescope", o.telescope_id, "telescope id")->capture_default_str();
  cli::number_option(app, "--domain", o.domain_id, "DDS domain id", {.min = 0, .max = cli::kMaxDomainId})->capture_default_str();
  app.add_option("--dds-config", o.dds_config, "Cyclone DDS configuration file (default: CYCLONEDDS_URI, else loopback only)");
  app.add_option("--to", o.to, "destination ADDR:PORT")->capture_default_str();
  app.add_flag("--allow-remote", o.allow_remote, "allow a destination that is not loopback");
  app.add_option("--pattern", o.pattern, "feed pattern: the profile's radiator names, 'x' = skip")->capture_default_str();
  app.add_option("--feed-origin", o.feed_origin, "UTC where the pattern's first step begins: ISO 8601 or ns")
      ->capture_default_str();
  cli::number_option(app, "--integration-ms", o.integration_ms, "integration length, 5 or 10", {.min = 5, .max = 10, .unit = "ms"})
      ->capture_default_str()
      ->check(CLI::IsMember({5U, 10U}));
  cli::number_option(app, "--thread-id", o.thread_id, "VDIF thread id", {.min = 0, .max = 1023})->capture_default_str();
  cli::number_option(app, "--snr", o.snr, "|signal| / rms noise per channel per spectrum", {.min = 1e-6, .max = 1e9})
      ->capture_default_str();
  cli::number_option(app, "--seed", o.seed, "noise seed", {.min = 0, .max = cli::kMaxSeed})->capture_default_str();
  cli::number_option(app, "--duration", o.duration_s, "stop after this long of stream",
                     {.min = 1e-3, .max = cli::kMaxSeconds, .unit = "s", .zero = "until stopped"})
      ->capture_default_str();
  app.add_flag("--full-band", o.full_band, "synthesize all 16384 channels (default: 19.0-23.0 GHz, the others 0)");
  cli::number_option(app, "--report-interval", o.report_interval_s, "progress line every",
                     {.min = 1e-3, .max = cli::kMaxPeriodSeconds, .unit = "s"})
      ->capture_default_str();
  corr::SynthesizerConfig sc;
  std::optional<control::TelescopeProfile> profile;
  // Cross-option checks after parsing; each names its option (exit 2).
  const auto check = [&] {
    try {
      profile = config::load_profile(o.profile);
    } catch (const config::ConfigError& e) {
      throw CLI::ValidationError("--profile", e.what());
    }
    const auto origin = corr::parse_utc_ns(o.feed_origin);
    if (!origin) {
      throw CLI::ValidationError("--feed-origin", "'" + o.feed_origin + "' is not a UTC time (ISO 8601 or ns)");
    }
    sc.feed_names = profile->radiator_names;
    sc.pattern = o.pattern;
    sc.feed_origin_ns = *origin;
    sc.integration_ms = o.integration_ms;
    sc.thread_id = o.thread_id;
    sc.snr = o.snr;
    sc.seed = o.seed;
    if (!o.full_band) {
      sc.first_channel = static_cast<int>((19.0e9 - corr::kChannel0Hz) / corr::kChannelWidthHz);  // 2616
      sc.end_channel = static_cast<int>((23.0e9 - corr::kChannel0Hz) / corr::kChannelWidthHz);    // 6616
    }
    try {
      corr::FeedPattern pattern(o.pattern, profile->radiator_names);
    } catch (const std::invalid_argument& e) {
      throw CLI::ValidationError("--pattern", "'" + o.pattern + "': " + e.what());
    }
    try {
      const auto [host, port] = correlator_net::parse_host_port(o.to);
      if (port == 0) throw std::invalid_argument("port must be 1..65535");
      boost::asio::io_context probe;
      correlator_net::DatagramSender sender(probe, host, port, o.allow_remote);  // refuses non-loopback
    } catch (const std::invalid_argument& e) {
      throw CLI::ValidationError("--to", "'" + o.to + "': " + e.what());
    }
  };
  if (const auto code = cli::parse_or_exit(app, argc, argv, "mao-correlator-emulator", out, err, check)) return *code;
  try {
    return run(o, *profile, sc, out, err);
  } catch (const std::invalid_argument& e) {
    err << "mao-correlator-emulator: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    err << "mao-correlator-emulator: " << e.what() << "\n";
    return 3;
  }
}

}  // namespace mao::tools
