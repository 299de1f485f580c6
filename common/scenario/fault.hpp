#pragma once
// Faults in scenario files (pure: std only). A scenario's [[fault]] entries
// say what goes wrong, where and when; the same list drives the batch
// simulator (mao-sim) and the distributed system, where the scenario player
// publishes it on "mao_fault" and only the simulated parts apply it
// (README, "Faults in scenario files").
//
// A fault is: an id, a kind, a target, a window [start_s, end_s) on the
// scenario's clock (end_s may be +inf: until the scenario ends; an
// instantaneous kind happens once, at start_s, and has end_s == start_s),
// and kind-specific parameters (Param slots; lengths in the profile's unit,
// angles in degrees, times in s). Windows of several faults may overlap:
// they compose in file order (see fault_injector.hpp).
//
// Who applies a kind (applied_by): the simulated EPL source and the batch
// simulator (sensor, radiator, homology-wrong-model), the scenario player
// and the batch simulator (elevation), the simulated drive and the batch
// simulator (actuator), mao-correlator-emulator (correlator path),
// mao-cosmos-emulator (COSMOS), or the campaign runner (processes, network,
// homology-silent). The runner's faults are parsed and validated here; the
// runner applies them (is_runner_fault(), target.name, the window).
//
// This header is the stable API the campaign runner builds on: kinds, target
// classes and parameters are added, never renamed.

#include <array>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace mao::scenario {

enum class FaultKind : std::uint8_t {
  // --- sensor / radiator: the EPL sample (simulated source, batch simulator)
  kFeedInvalid,      // "feed-invalid": the feed's valid flag false (a dropout)
  kFeedFrozen,       // "feed-frozen": the feed repeats its value from just before start_s
  kFeedBias,         // "feed-bias": y += amount (a step)
  kFeedDrift,        // "feed-drift": y += amount/s x (t - start_s)
  kFeedNoise,        // "feed-noise": y += N(0, amount^2), seeded (a noise burst)
  kFeedNonFinite,    // "feed-nonfinite": y = NaN, +inf or -inf (the feed still says valid)
  kFeedSpikes,       // "feed-spikes": y += amount on every count-th sample, or with probability fraction
  kSamplesDropped,   // "samples-dropped": a fraction of whole samples not published, seeded
  kSampleDelay,      // "sample-delay": published delay_s (+ uniform [0, jitter_s)) after it was measured
  kSensorSilent,     // "sensor-silent": no sample published at all
  kTimestampSkew,    // "timestamp-skew": source_time += offset_s on every sample in the window
  kTimestampJump,    // "timestamp-jump" (instant): one sample stamped offset_s off
  kSequenceReset,    // "sequence-reset" (instant): a new writer incarnation, sequence from 1 (a restarted writer)
  // --- elevation / homology
  kElevationJump,    // "elevation-jump": the elevation published += amount degrees (scenario player, batch)
  kHomologySilent,   // "homology-silent": mao-homology stopped (SIGSTOP/SIGCONT by the runner): stale correction
  kHomologyWrongModel,  // "homology-wrong-model": the true homology is factor x the model + amount (simulated source, batch)
  // --- actuator / drive (simulated drive, batch simulator)
  kAxisStalled,      // "axis-stalled": the axis does not move
  kDriveSlow,        // "drive-slow": the axis's time constant x factor
  kTravelReduced,    // "travel-reduced": the axis cannot go beyond +-amount
  kDriveFault,       // "drive-fault": the drive in FAULT: nothing moves, the drive reports it
  kCommandsLost,     // "commands-lost": a fraction of the commands never reach the drive, seeded
  // --- correlator path (mao-correlator-emulator)
  kDatagramLoss,       // "datagram-loss": a fraction of the VDIF datagrams not sent
  kDatagramReorder,    // "datagram-reorder": a fraction of the datagrams swapped with the next
  kDatagramDuplicate,  // "datagram-duplicate": a fraction of the datagrams sent twice
  kDatagramTruncate,   // "datagram-truncate": a fraction of the datagrams cut to count bytes
  kDatagramGarbage,    // "datagram-garbage": a fraction of the datagrams replaced by random bytes
  kStreamGap,          // "stream-gap": nothing sent
  kSnrDrop,            // "snr-drop": the spectra synthesized at SNR factor
  kSwitchSlip,         // "switch-slip": the optical switch count steps ahead of the pattern
  kTimeGlitch,         // "time-glitch" (instant): one spectrum sent again stamped offset_s later
  // --- COSMOS (mao-cosmos-emulator)
  kCosmosDrop,        // "cosmos-drop": every request answered by closing the connection
  kCosmosLate,        // "cosmos-late": every reply delay_s late
  kCosmosGarbage,     // "cosmos-garbage": every request answered with a garbage line
  kCosmosDisconnect,  // "cosmos-disconnect": every connection closed at start_s, new ones refused
  kCosmosRefuse,      // "cosmos-refuse": pushsub answered "error: ..." (the command refused)
  // --- processes and network (the campaign runner)
  kProcessKill,       // "process-kill": kill -9 at start_s, restarted at end_s (inf: not restarted)
  kProcessStop,       // "process-stop": SIGSTOP at start_s, SIGCONT at end_s
  kSecondInstance,    // "second-instance": a second instance of the role started at start_s, stopped at end_s
  kNetworkPartition,  // "network-partition": the host cut off at start_s, rejoined at end_s
  kNetworkBandwidth,  // "network-bandwidth": the host's links limited to amount kbit/s
};
inline constexpr std::size_t kFaultKindCount = static_cast<std::size_t>(FaultKind::kNetworkBandwidth) + 1;

// What a target names.
enum class TargetClass : std::uint8_t {
  kRadiator,    // "radiator:<name>" (a profile radiator) or "radiator:*" (every one)
  kSensor,      // "sensor": the EPL stream as a whole
  kElevation,   // "elevation"
  kHomology,    // "homology"
  kAxis,        // "axis:<name>" (a profile axis) or "axis:*"
  kDrive,       // "drive": the subreflector drive as a whole
  kCorrelator,  // "correlator": the VDIF stream of mao-correlator-emulator
  kCosmos,      // "cosmos": mao-cosmos-emulator
  kService,     // "service:<component>" (kKnownServices)
  kHost,        // "host:<name>" (a host of the site; checked by the runner)
};

// Who applies a kind.
enum class FaultApplier : std::uint8_t {
  kEplSource,           // the simulated EPL source (sensor bridge --source simulated) and the batch simulator
  kScenarioPlayer,      // the scenario player (what it publishes) and the batch simulator
  kDrive,               // the simulated drive (mao-actuator --backend simulated) and the batch simulator
  kCorrelatorEmulator,  // mao-correlator-emulator
  kCosmosEmulator,      // mao-cosmos-emulator
  kRunner,              // the campaign runner (signals, processes, network)
};

// The kind-specific parameters, by slot. The TOML key of each slot depends
// on the kind (kind_spec(kind).params); e.g. amount is `bias` for
// feed-bias, `rate_per_s` for feed-drift, `sigma` for feed-noise.
enum class Param : std::uint8_t {
  kAmount,    // a length (profile unit), degrees (elevation-jump), kbit/s (bandwidth), or NaN/inf (feed-nonfinite)
  kFactor,    // a multiplier (drive-slow, homology scale) or an SNR
  kFraction,  // a probability in [0, 1]
  kDelayS,    // s
  kJitterS,   // s
  kOffsetS,   // s (time offsets)
  kCount,     // an integer: every count-th sample, steps, bytes
};
inline constexpr std::size_t kParamCount = 7;

const char* to_string(FaultKind kind) noexcept;       // "feed-invalid", ...
const char* to_string(TargetClass target) noexcept;   // "radiator", ...
const char* to_string(FaultApplier applier) noexcept; // "simulated EPL source", ...
std::optional<FaultKind> fault_kind_from(std::string_view name) noexcept;

// Services a "service:" target may name (the components of mao_status, and
// the emulators).
inline constexpr std::array<const char*, 7> kKnownServices{
    "controller", "actuator", "sensor-bridge", "homology", "scenario-player", "correlator-emulator", "cosmos-emulator"};

struct FaultTarget {
  TargetClass target_class = TargetClass::kSensor;
  std::string name;  // radiator / axis / service / host name; "*" for every radiator / axis; "" otherwise
  int index = -1;    // radiator or axis index in the profile; -1: every one (or not indexed)
  // "radiator:c", "sensor", "axis:*", "service:controller" (as written).
  std::string text() const;
  bool all() const noexcept { return index < 0; }
};

enum class FaultState : std::uint8_t { kPending, kActive, kCleared };
const char* to_string(FaultState state) noexcept;  // "pending", "active", "cleared"

struct Fault {
  std::string id;  // the `id` key, or "fault[<k>]" (k: its index in the file)
  FaultKind kind = FaultKind::kFeedInvalid;
  FaultTarget target;
  double start_s = 0.0;
  double end_s = std::numeric_limits<double>::infinity();  // == start_s for an instant kind
  std::array<double, kParamCount> params{};  // see Param and kind_spec(kind)
  std::uint64_t seed = 1;                    // kinds with randomness (noise, fractions, jitter)
  std::string description;                   // optional, for reports

  double param(Param p) const noexcept { return params[static_cast<std::size_t>(p)]; }
  void set(Param p, double v) noexcept { params[static_cast<std::size_t>(p)] = v; }
  bool instant() const noexcept;
  // Active on the scenario's clock: start_s <= t < end_s (an instant kind:
  // never "active"; it fires once, on the first sample at t >= start_s).
  bool active(double t_s) const noexcept { return t_s >= start_s && t_s < end_s; }
  FaultState state(double t_s) const noexcept;
  FaultApplier applied_by() const noexcept;
  bool is_runner_fault() const noexcept { return applied_by() == FaultApplier::kRunner; }
  // "feed-bias radiator:c [10, 20) s bias=0.001" for logs and reports.
  std::string summary() const;
};

// How a parameter is read from the scenario file.
enum class ParamRule : std::uint8_t {
  kAny,          // any finite number
  kPositive,     // > 0
  kNonNegative,  // >= 0
  kProbability,  // in (0, 1]
  kAtLeastOne,   // >= 1 (a factor)
  kCountPositive // an integer >= 1
};

struct ParamSpec {
  const char* key;     // TOML key
  Param slot;
  bool required;
  double fallback;     // when not required and absent
  ParamRule rule;
  bool length;         // converted from the scenario's length unit to the profile's
  const char* meaning; // for the README and messages
};

struct KindSpec {
  FaultKind kind;
  const char* name;
  TargetClass target;
  bool instant;        // happens once at start_s: no end_s / duration_s
  bool seeded;         // takes `seed`
  FaultApplier applier;
  std::vector<ParamSpec> params;
  const char* semantics;  // one line, for the README and --list
};

const KindSpec& kind_spec(FaultKind kind) noexcept;
const std::vector<KindSpec>& all_kind_specs() noexcept;

// Names of the kinds, comma separated (for "unknown kind" messages).
std::string known_fault_kinds();

// Parses a target string against the profile's radiator and axis names for
// the kind's target class; throws std::invalid_argument with the reason
// (e.g. `no radiator "q" in the profile (known: c, t, r, b, l)`).
FaultTarget parse_target(std::string_view text, TargetClass expected, const std::vector<std::string>& radiator_names,
                         const std::vector<std::string>& axis_names);

// Checks a list of faults (ids unique, windows start_s >= 0 and finite,
// end_s > start_s unless instant, targets indexed within m / n); throws
// std::invalid_argument naming the fault. Used by Scenario's constructor.
void validate_faults(const std::vector<Fault>& faults, std::size_t radiators, std::size_t axes);

}  // namespace mao::scenario
