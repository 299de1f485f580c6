#include "scenario/fault.hpp"

#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>
#include <stdexcept>

namespace mao::scenario {

namespace {

using P = Param;
using R = ParamRule;
using T = TargetClass;
using A = FaultApplier;

std::vector<KindSpec> make_specs() {
  const double kNoFallback = 0.0;
  return {
      {FaultKind::kFeedInvalid, "feed-invalid", T::kRadiator, false, false, A::kEplSource, {},
       "the feed's valid flag is false (a dropout): the controller leaves it out, or holds with too few"},
      {FaultKind::kFeedFrozen, "feed-frozen", T::kRadiator, false, false, A::kEplSource, {},
       "the feed repeats the value it had on the last sample before start_s, marked valid"},
      {FaultKind::kFeedBias, "feed-bias", T::kRadiator, false, false, A::kEplSource,
       {{"bias", P::kAmount, true, kNoFallback, R::kAny, true, "added to y, length unit"}},
       "y += bias (a step on the feed)"},
      {FaultKind::kFeedDrift, "feed-drift", T::kRadiator, false, false, A::kEplSource,
       {{"rate_per_s", P::kAmount, true, kNoFallback, R::kAny, true, "drift rate, length unit per s"}},
       "y += rate_per_s x (t - start_s)"},
      {FaultKind::kFeedNoise, "feed-noise", T::kRadiator, false, true, A::kEplSource,
       {{"sigma", P::kAmount, true, kNoFallback, R::kPositive, true, "standard deviation, length unit"}},
       "y += N(0, sigma^2) per sample, seeded (a noise burst)"},
      {FaultKind::kFeedNonFinite, "feed-nonfinite", T::kRadiator, false, false, A::kEplSource,
       {{"value", P::kAmount, false, std::numeric_limits<double>::quiet_NaN(), R::kAny, false,
         "\"nan\", \"inf\" or \"-inf\" (default \"nan\")"}},
       "y = NaN / +inf / -inf with the feed still marked valid: the controller must refuse the value"},
      {FaultKind::kFeedSpikes, "feed-spikes", T::kRadiator, false, true, A::kEplSource,
       {{"amplitude", P::kAmount, true, kNoFallback, R::kAny, true, "spike height, length unit"},
        {"every", P::kCount, false, 0.0, R::kCountPositive, false, "a spike on every N-th sample of the window"},
        {"probability", P::kFraction, false, 0.0, R::kProbability, false, "or: a spike with this probability, seeded"}},
       "y += amplitude on every N-th sample (every) or at random (probability); exactly one of the two"},
      {FaultKind::kSamplesDropped, "samples-dropped", T::kSensor, false, true, A::kEplSource,
       {{"fraction", P::kFraction, true, kNoFallback, R::kProbability, false, "share of samples not published"}},
       "each sample is not published with probability fraction, seeded"},
      {FaultKind::kSampleDelay, "sample-delay", T::kSensor, false, true, A::kEplSource,
       {{"delay_s", P::kDelayS, true, kNoFallback, R::kNonNegative, false, "publication delay, s"},
        {"jitter_s", P::kJitterS, false, 0.0, R::kNonNegative, false, "plus uniform [0, jitter_s), seeded"}},
       "each sample is published delay_s (+ jitter) after it was measured, stamped with its measurement time"},
      {FaultKind::kSensorSilent, "sensor-silent", T::kSensor, false, false, A::kEplSource, {},
       "no EPL sample is published"},
      {FaultKind::kTimestampSkew, "timestamp-skew", T::kSensor, false, false, A::kEplSource,
       {{"offset_s", P::kOffsetS, true, kNoFallback, R::kAny, false, "added to every source time, s"}},
       "source_time_ns += offset_s on every sample in the window (a writer's clock off)"},
      {FaultKind::kTimestampJump, "timestamp-jump", T::kSensor, true, false, A::kEplSource,
       {{"offset_s", P::kOffsetS, true, kNoFallback, R::kAny, false, "added to that sample's source time, s"}},
       "one sample, the first at t >= start_s, stamped offset_s off (a glitch)"},
      {FaultKind::kSequenceReset, "sequence-reset", T::kSensor, true, false, A::kEplSource, {},
       "from start_s the samples come from a new writer incarnation, sequence from 1 (a restarted writer)"},
      {FaultKind::kElevationJump, "elevation-jump", T::kElevation, false, false, A::kScenarioPlayer,
       {{"delta_deg", P::kAmount, true, kNoFallback, R::kAny, false, "added to the elevation, degrees"}},
       "the elevation published (and seen by the batch simulator) += delta_deg"},
      {FaultKind::kHomologySilent, "homology-silent", T::kHomology, false, false, A::kRunner, {},
       "mao-homology stopped (SIGSTOP at start_s, SIGCONT at end_s): its correction goes stale"},
      {FaultKind::kHomologyWrongModel, "homology-wrong-model", T::kHomology, false, false, A::kEplSource,
       {{"scale", P::kFactor, false, 1.0, R::kAny, false, "the true homology is scale x the model ..."},
        {"offset", P::kAmount, false, 0.0, R::kAny, true, "... + offset, length unit"}},
       "the world's homology is scale x g_model(el) + offset: the controller's model is wrong by the difference"},
      {FaultKind::kAxisStalled, "axis-stalled", T::kAxis, false, false, A::kDrive, {},
       "the axis does not move (its position held); it follows its target again after end_s"},
      {FaultKind::kDriveSlow, "drive-slow", T::kAxis, false, false, A::kDrive,
       {{"factor", P::kFactor, true, kNoFallback, R::kPositive, false, "time constant multiplied by"}},
       "the axis's time constant is T x factor"},
      {FaultKind::kTravelReduced, "travel-reduced", T::kAxis, false, false, A::kDrive,
       {{"limit", P::kAmount, true, kNoFallback, R::kNonNegative, true, "reachable travel, +-, length unit"}},
       "the axis cannot go beyond +-limit (its target is clamped there by the mechanics)"},
      {FaultKind::kDriveFault, "drive-fault", T::kDrive, false, false, A::kDrive, {},
       "the drive in FAULT: no axis moves and the drive reports it (the actuator shows input trouble)"},
      {FaultKind::kCommandsLost, "commands-lost", T::kDrive, false, true, A::kDrive,
       {{"fraction", P::kFraction, false, 1.0, R::kProbability, false, "share of commands lost (default 1)"}},
       "each command is lost before the drive with probability fraction, seeded: the drive follows the previous one"},
      {FaultKind::kDatagramLoss, "datagram-loss", T::kCorrelator, false, true, A::kCorrelatorEmulator,
       {{"fraction", P::kFraction, true, kNoFallback, R::kProbability, false, "share of datagrams not sent"}},
       "each VDIF datagram is not sent with probability fraction, seeded"},
      {FaultKind::kDatagramReorder, "datagram-reorder", T::kCorrelator, false, true, A::kCorrelatorEmulator,
       {{"fraction", P::kFraction, true, kNoFallback, R::kProbability, false, "share of datagrams swapped"}},
       "each datagram is swapped with the next one with probability fraction, seeded"},
      {FaultKind::kDatagramDuplicate, "datagram-duplicate", T::kCorrelator, false, true, A::kCorrelatorEmulator,
       {{"fraction", P::kFraction, true, kNoFallback, R::kProbability, false, "share of datagrams sent twice"}},
       "each datagram is sent twice with probability fraction, seeded"},
      {FaultKind::kDatagramTruncate, "datagram-truncate", T::kCorrelator, false, true, A::kCorrelatorEmulator,
       {{"fraction", P::kFraction, true, kNoFallback, R::kProbability, false, "share of datagrams truncated"},
        {"bytes", P::kCount, false, 512.0, R::kCountPositive, false, "length sent, bytes (default 512)"}},
       "each datagram is cut to `bytes` with probability fraction, seeded"},
      {FaultKind::kDatagramGarbage, "datagram-garbage", T::kCorrelator, false, true, A::kCorrelatorEmulator,
       {{"fraction", P::kFraction, true, kNoFallback, R::kProbability, false, "share of datagrams replaced"}},
       "each datagram is replaced by random bytes of its length with probability fraction, seeded"},
      {FaultKind::kStreamGap, "stream-gap", T::kCorrelator, false, false, A::kCorrelatorEmulator, {},
       "no datagram is sent"},
      {FaultKind::kSnrDrop, "snr-drop", T::kCorrelator, false, false, A::kCorrelatorEmulator,
       {{"snr", P::kFactor, true, kNoFallback, R::kPositive, false, "|signal| / rms noise per channel"}},
       "the spectra are synthesized at this SNR"},
      {FaultKind::kSwitchSlip, "switch-slip", T::kCorrelator, false, false, A::kCorrelatorEmulator,
       {{"steps", P::kCount, false, 1.0, R::kCountPositive, false, "pattern steps the switch is ahead (default 1)"}},
       "the optical switch runs `steps` ahead of the pattern the bridge expects: spectra carry the wrong feed"},
      {FaultKind::kTimeGlitch, "time-glitch", T::kCorrelator, true, false, A::kCorrelatorEmulator,
       {{"offset_s", P::kOffsetS, false, 1000.0, R::kAny, false, "how far the glitch is stamped, s (default 1000)"}},
       "the spectrum at start_s is sent again stamped offset_s later (a corrupt or replayed time)"},
      {FaultKind::kCosmosDrop, "cosmos-drop", T::kCosmos, false, false, A::kCosmosEmulator, {},
       "every request is answered by closing the connection"},
      {FaultKind::kCosmosLate, "cosmos-late", T::kCosmos, false, false, A::kCosmosEmulator,
       {{"delay_s", P::kDelayS, true, kNoFallback, R::kPositive, false, "reply delay, s"}},
       "every reply is written delay_s late"},
      {FaultKind::kCosmosGarbage, "cosmos-garbage", T::kCosmos, false, false, A::kCosmosEmulator, {},
       "every request is answered with a garbage line"},
      {FaultKind::kCosmosDisconnect, "cosmos-disconnect", T::kCosmos, false, false, A::kCosmosEmulator, {},
       "every connection is closed at start_s and new ones are closed at once until end_s"},
      {FaultKind::kCosmosRefuse, "cosmos-refuse", T::kCosmos, false, false, A::kCosmosEmulator, {},
       "every pushsub is answered \"error: ...\" (the command refused), pullwte still answered"},
      {FaultKind::kProcessKill, "process-kill", T::kService, false, false, A::kRunner, {},
       "kill -9 of the service at start_s, restarted at end_s (end_s = inf: not restarted)"},
      {FaultKind::kProcessStop, "process-stop", T::kService, false, false, A::kRunner, {},
       "SIGSTOP of the service at start_s, SIGCONT at end_s"},
      {FaultKind::kSecondInstance, "second-instance", T::kService, false, false, A::kRunner, {},
       "a second instance of the service's role started at start_s, stopped at end_s"},
      {FaultKind::kNetworkPartition, "network-partition", T::kHost, false, false, A::kRunner, {},
       "the host cut off from the others at start_s, rejoined at end_s (multi-host runs)"},
      {FaultKind::kNetworkBandwidth, "network-bandwidth", T::kHost, false, false, A::kRunner,
       {{"kbit_s", P::kAmount, true, kNoFallback, R::kPositive, false, "bandwidth limit, kbit/s"}},
       "the host's links limited to kbit_s (multi-host runs)"},
  };
}

}  // namespace

const std::vector<KindSpec>& all_kind_specs() noexcept {
  static const std::vector<KindSpec> specs = [] {
    auto s = make_specs();
    // Indexed by kind: the table lists every kind once, in enum order.
    for (std::size_t i = 0; i < s.size(); ++i) {
      if (static_cast<std::size_t>(s[i].kind) != i) std::abort();
    }
    if (s.size() != kFaultKindCount) std::abort();
    return s;
  }();
  return specs;
}

const KindSpec& kind_spec(FaultKind kind) noexcept { return all_kind_specs()[static_cast<std::size_t>(kind)]; }

const char* to_string(FaultKind kind) noexcept { return kind_spec(kind).name; }

const char* to_string(TargetClass target) noexcept {
  switch (target) {
    case TargetClass::kRadiator: return "radiator";
    case TargetClass::kSensor: return "sensor";
    case TargetClass::kElevation: return "elevation";
    case TargetClass::kHomology: return "homology";
    case TargetClass::kAxis: return "axis";
    case TargetClass::kDrive: return "drive";
    case TargetClass::kCorrelator: return "correlator";
    case TargetClass::kCosmos: return "cosmos";
    case TargetClass::kService: return "service";
    case TargetClass::kHost: return "host";
  }
  return "unknown";
}

const char* to_string(FaultApplier applier) noexcept {
  switch (applier) {
    case FaultApplier::kEplSource: return "simulated EPL source";
    case FaultApplier::kScenarioPlayer: return "scenario player";
    case FaultApplier::kDrive: return "simulated drive";
    case FaultApplier::kCorrelatorEmulator: return "mao-correlator-emulator";
    case FaultApplier::kCosmosEmulator: return "mao-cosmos-emulator";
    case FaultApplier::kRunner: return "campaign runner";
  }
  return "unknown";
}

const char* to_string(FaultState state) noexcept {
  switch (state) {
    case FaultState::kPending: return "pending";
    case FaultState::kActive: return "active";
    case FaultState::kCleared: return "cleared";
  }
  return "unknown";
}

std::optional<FaultKind> fault_kind_from(std::string_view name) noexcept {
  for (const auto& s : all_kind_specs()) {
    if (name == s.name) return s.kind;
  }
  return std::nullopt;
}

std::string known_fault_kinds() {
  std::string out;
  for (const auto& s : all_kind_specs()) out += (out.empty() ? "" : ", ") + std::string(s.name);
  return out;
}

std::string FaultTarget::text() const {
  const std::string c = to_string(target_class);
  return name.empty() ? c : c + ":" + name;
}

bool Fault::instant() const noexcept { return kind_spec(kind).instant; }

FaultApplier Fault::applied_by() const noexcept { return kind_spec(kind).applier; }

FaultState Fault::state(double t_s) const noexcept {
  if (t_s < start_s) return FaultState::kPending;
  if (instant()) return FaultState::kCleared;  // happened
  return t_s < end_s ? FaultState::kActive : FaultState::kCleared;
}

std::string Fault::summary() const {
  std::ostringstream s;
  s << id << ": " << to_string(kind) << ' ' << target.text() << ' ';
  if (instant()) {
    s << "at " << start_s << " s";
  } else {
    s << '[' << start_s << ", " << end_s << ") s";
  }
  for (const auto& p : kind_spec(kind).params) {
    const double v = param(p.slot);
    if (p.slot == Param::kCount && v == 0.0) continue;
    if (p.slot == Param::kFraction && v == 0.0 && !p.required) continue;
    s << ' ' << p.key << '=' << v;
  }
  return s.str();
}

namespace {
std::string joined(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

bool has_name(TargetClass c) {
  return c == TargetClass::kRadiator || c == TargetClass::kAxis || c == TargetClass::kService || c == TargetClass::kHost;
}
}  // namespace

FaultTarget parse_target(std::string_view text, TargetClass expected, const std::vector<std::string>& radiator_names,
                         const std::vector<std::string>& axis_names) {
  const std::string expected_name = to_string(expected);
  const auto colon = text.find(':');
  const std::string cls(text.substr(0, colon));
  const std::string name = colon == std::string_view::npos ? std::string() : std::string(text.substr(colon + 1));
  auto form = [&] {
    switch (expected) {
      case TargetClass::kRadiator: return std::string("\"radiator:<name>\" or \"radiator:*\"");
      case TargetClass::kAxis: return std::string("\"axis:<name>\" or \"axis:*\"");
      case TargetClass::kService: return std::string("\"service:<component>\"");
      case TargetClass::kHost: return std::string("\"host:<name>\"");
      default: return "\"" + expected_name + "\"";
    }
  };
  if (cls != expected_name) {
    throw std::invalid_argument("this kind's target is " + form());
  }
  FaultTarget t;
  t.target_class = expected;
  if (!has_name(expected)) {
    if (colon != std::string_view::npos) throw std::invalid_argument("this kind's target is " + form() + ", without a name");
    return t;
  }
  if (name.empty()) throw std::invalid_argument("this kind's target is " + form() + ": the name is missing");
  t.name = name;
  const auto indexed = [&](const std::vector<std::string>& names, const char* what) {
    if (name == "*") return;
    const auto it = std::find(names.begin(), names.end(), name);
    if (it == names.end()) {
      throw std::invalid_argument(std::string("no ") + what + " \"" + name + "\" in the profile (known: " + joined(names) +
                                  ", or * for every one)");
    }
    t.index = static_cast<int>(it - names.begin());
  };
  switch (expected) {
    case TargetClass::kRadiator: indexed(radiator_names, "radiator"); break;
    case TargetClass::kAxis: indexed(axis_names, "axis"); break;
    case TargetClass::kService: {
      const bool known = std::any_of(kKnownServices.begin(), kKnownServices.end(),
                                     [&](const char* s) { return name == s; });
      if (!known) {
        std::vector<std::string> names(kKnownServices.begin(), kKnownServices.end());
        throw std::invalid_argument("no service \"" + name + "\" (known: " + joined(names) + ")");
      }
      break;
    }
    default: break;  // hosts: checked against the site by the runner
  }
  return t;
}

void validate_faults(const std::vector<Fault>& faults, std::size_t radiators, std::size_t axes) {
  std::set<std::string> ids;
  for (const auto& f : faults) {
    const std::string where = "fault \"" + f.id + "\" (" + to_string(f.kind) + ")";
    if (f.id.empty()) throw std::invalid_argument("a fault (" + std::string(to_string(f.kind)) + ") has no id");
    if (!ids.insert(f.id).second) throw std::invalid_argument(where + ": id used twice");
    if (!std::isfinite(f.start_s) || f.start_s < 0.0) throw std::invalid_argument(where + ": start_s must be finite and >= 0");
    if (f.instant()) {
      if (f.end_s != f.start_s) throw std::invalid_argument(where + ": is instantaneous, end_s must equal start_s");
    } else if (std::isnan(f.end_s) || !(f.end_s > f.start_s)) {
      throw std::invalid_argument(where + ": needs end_s > start_s");
    }
    if (f.target.target_class != kind_spec(f.kind).target) {
      throw std::invalid_argument(where + ": target class " + to_string(f.target.target_class) + ", expected " +
                                  to_string(kind_spec(f.kind).target));
    }
    const std::size_t limit = f.target.target_class == TargetClass::kRadiator ? radiators
                              : f.target.target_class == TargetClass::kAxis   ? axes
                                                                              : 0;
    if (f.target.index >= 0 && static_cast<std::size_t>(f.target.index) >= limit) {
      throw std::invalid_argument(where + ": target index " + std::to_string(f.target.index) + " out of range");
    }
    for (std::size_t p = 0; p < kParamCount; ++p) {
      const bool may_be_non_finite = f.kind == FaultKind::kFeedNonFinite && p == static_cast<std::size_t>(Param::kAmount);
      if (!may_be_non_finite && !std::isfinite(f.params[p])) {
        throw std::invalid_argument(where + ": a parameter is not finite");
      }
    }
  }
}

}  // namespace mao::scenario
