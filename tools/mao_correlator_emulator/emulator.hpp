#pragma once
// mao-correlator-emulator: the correlator as the sensor bridge sees it, driven
// by the simulated world, so the loop closes through the real VDIF ingest path.
//
// It follows the world as the bridge's simulated source does - drive position
// p from mao_state, disturbance w from mao_disturbance, elevation from
// mao_elevation - and waits until it has heard all three. For each
// integration (5 or 10 ms, stepped through the feed pattern from the feed
// origin, as the optical switch does) it computes the true EPL
//   y = M p + g_true(gamma) + w          (the --profile's M and homology; profile
//                                          unit -> metres)
// and synthesizes that spectrum's 64 VDIF frames (correlator::Synthesizer:
// phase 2 pi EPL f / c on a bandpass, noise set by --snr, seeded), sending them
// over UDP when the integration ends, at real pace, with the wall clock as
// UTC. --profile may differ from the controller's (model error). Spectra it
// cannot send on time (more than 50 ms late) are skipped and counted, as
// lost spectra of a real stream would be. To keep real time it synthesizes
// only the channels of 19.0-23.0 GHz (the estimator's default band with a
// margin) and writes the others as 0; --full-band synthesizes all 16384.
//
// Destinations must be loopback unless --allow-remote is given.

#include <cstdint>
#include <iosfwd>
#include <string>

namespace mao::tools {

struct CorrelatorEmulatorOptions {
  std::string profile = "nobeyama45m-paper";
  std::string telescope_id = "nobeyama45m";
  int domain_id = 0;
  std::string dds_config;
  std::string to = "127.0.0.1:11111";
  bool allow_remote = false;
  std::string pattern = "c t r b l";
  std::string feed_origin = "0";
  std::uint32_t integration_ms = 10;
  std::uint32_t thread_id = 0;
  double snr = 100.0;
  std::uint64_t seed = 1;
  double duration_s = 0.0;  // 0: until SIGINT / SIGTERM
  double report_interval_s = 5.0;
  bool full_band = false;  // synthesize all 16384 channels, not only 19.0-23.0 GHz
};

// The command line: parses, validates (exit 2 naming the option), runs.
// Exit codes: 0 done, 2 bad argument or configuration, 3 network or DDS failure.
int run_correlator_emulator(int argc, const char* const* argv, std::ostream& out, std::ostream& err);

}  // namespace mao::tools
