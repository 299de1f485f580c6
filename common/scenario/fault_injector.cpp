#include "scenario/fault_injector.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace mao::scenario {

namespace {

std::vector<Fault> applied_by(const std::vector<Fault>& faults, FaultApplier who) {
  std::vector<Fault> out;
  for (const auto& f : faults) {
    if (f.applied_by() == who) out.push_back(f);
  }
  return out;
}

void check_index(const Fault& f, Eigen::Index count, const char* what) {
  if (f.target.index >= count) {
    throw std::invalid_argument("fault \"" + f.id + "\" (" + to_string(f.kind) + ") targets " + what + " " +
                                std::to_string(f.target.index) + " of " + std::to_string(count));
  }
}

double uniform(std::mt19937_64& rng) noexcept { return std::uniform_real_distribution<double>(0.0, 1.0)(rng); }

// Whether a fault acts on the sample at t_s; instant kinds once per pass.
bool acts(const Fault& f, double t_s, bool& fired) noexcept {
  if (!f.instant()) return f.active(t_s);
  if (t_s < f.start_s) {
    fired = false;  // the clock went back (a looping player): it may fire again
    return false;
  }
  if (fired) return false;
  fired = true;
  return true;
}

}  // namespace

EplFaultInjector::EplFaultInjector(const std::vector<Fault>& faults, Eigen::Index radiators)
    : faults_(applied_by(faults, FaultApplier::kEplSource)), last_y_(Eigen::VectorXd::Zero(radiators)) {
  for (const auto& f : faults_) {
    if (f.target.target_class == TargetClass::kRadiator) check_index(f, radiators, "radiator");
    State s;
    s.rng.seed(f.seed);
    s.frozen = Eigen::VectorXd::Zero(radiators);
    states_.push_back(std::move(s));
  }
}

const EplFaultEffect& EplFaultInjector::apply(double t_s, Eigen::Ref<Eigen::VectorXd> y,
                                              Eigen::Ref<Eigen::Matrix<bool, Eigen::Dynamic, 1>> valid,
                                              const Eigen::Ref<const Eigen::VectorXd>& g_true) noexcept {
  effect_ = EplFaultEffect{};
  const Eigen::Index m = y.size();
  for (std::size_t k = 0; k < faults_.size(); ++k) {
    const Fault& f = faults_[k];
    State& st = states_[k];
    if (!acts(f, t_s, st.fired)) {
      st.was_active = false;
      continue;
    }
    if (!st.was_active) {  // the window opens on this sample
      st.samples = 0;
      if (f.kind == FaultKind::kFeedFrozen) {
        if (have_last_) {
          st.frozen = last_y_;
        } else {
          st.frozen = y;
        }
      }
    }
    st.was_active = !f.instant();
    ++st.samples;
    ++effect_.faults_acting;
    const Eigen::Index first = f.target.target_class == TargetClass::kRadiator && !f.target.all() ? f.target.index : 0;
    const Eigen::Index last = f.target.target_class == TargetClass::kRadiator && !f.target.all() ? f.target.index + 1 : m;
    const double amount = f.param(Param::kAmount);
    switch (f.kind) {
      case FaultKind::kFeedInvalid:
        for (Eigen::Index i = first; i < last; ++i) valid(i) = false;
        break;
      case FaultKind::kFeedFrozen:
        for (Eigen::Index i = first; i < last; ++i) y(i) = st.frozen(i);
        break;
      case FaultKind::kFeedBias:
        for (Eigen::Index i = first; i < last; ++i) y(i) += amount;
        break;
      case FaultKind::kFeedDrift:
        for (Eigen::Index i = first; i < last; ++i) y(i) += amount * (t_s - f.start_s);
        break;
      case FaultKind::kFeedNoise:
        for (Eigen::Index i = first; i < last; ++i) y(i) += amount * std::normal_distribution<double>(0.0, 1.0)(st.rng);
        break;
      case FaultKind::kFeedNonFinite:
        for (Eigen::Index i = first; i < last; ++i) y(i) = amount;
        break;
      case FaultKind::kFeedSpikes: {
        const double every = f.param(Param::kCount);
        const bool spike = every >= 1.0 ? st.samples % static_cast<std::uint64_t>(every) == 0
                                        : uniform(st.rng) < f.param(Param::kFraction);
        if (spike) {
          for (Eigen::Index i = first; i < last; ++i) y(i) += amount;
        }
        break;
      }
      case FaultKind::kSamplesDropped:
        if (uniform(st.rng) < f.param(Param::kFraction)) effect_.publish = false;
        break;
      case FaultKind::kSampleDelay:
        effect_.delay_s += f.param(Param::kDelayS) +
                           (f.param(Param::kJitterS) > 0.0 ? f.param(Param::kJitterS) * uniform(st.rng) : 0.0);
        break;
      case FaultKind::kSensorSilent:
        effect_.publish = false;
        break;
      case FaultKind::kTimestampSkew:
      case FaultKind::kTimestampJump:
        effect_.time_offset_s += f.param(Param::kOffsetS);
        break;
      case FaultKind::kSequenceReset:
        effect_.new_incarnation = true;
        break;
      case FaultKind::kHomologyWrongModel:
        for (Eigen::Index i = 0; i < m; ++i) y(i) += (f.param(Param::kFactor) - 1.0) * g_true(i) + amount;
        break;
      default:
        break;  // not an EPL fault (never kept)
    }
  }
  last_y_ = y;
  have_last_ = true;
  return effect_;
}

double elevation_offset_deg(const std::vector<Fault>& faults, double t_s) noexcept {
  double offset = 0.0;
  for (const auto& f : faults) {
    if (f.kind == FaultKind::kElevationJump && f.active(t_s)) offset += f.param(Param::kAmount);
  }
  return offset;
}

DriveFaultInjector::DriveFaultInjector(const std::vector<Fault>& faults, const Eigen::VectorXd& time_constants_s)
    : faults_(applied_by(faults, FaultApplier::kDrive)), time_constants_s_(time_constants_s) {
  for (Eigen::Index i = 0; i < time_constants_s_.size(); ++i) {
    if (!std::isfinite(time_constants_s_(i)) || !(time_constants_s_(i) > 0.0)) {
      throw std::invalid_argument("drive fault injector: time constant " + std::to_string(time_constants_s_(i)) +
                                  " s of axis " + std::to_string(i) + " must be finite and > 0");
    }
  }
  for (const auto& f : faults_) {
    if (f.target.target_class == TargetClass::kAxis) check_index(f, time_constants_s_.size(), "axis");
    rngs_.emplace_back(f.seed);
  }
}

void DriveFaultInjector::step(double t_s, Eigen::Ref<Eigen::VectorXd> p, const Eigen::Ref<const Eigen::VectorXd>& target,
                              double h) noexcept {
  if (!(h > 0.0) || !std::isfinite(h) || !target.allFinite()) return;
  for (Eigen::Index i = 0; i < p.size(); ++i) {
    double tau = time_constants_s_(i);
    double goal = target(i);
    bool moves = true;
    for (const auto& f : faults_) {
      if (!f.active(t_s)) continue;
      const bool on_axis = f.target.target_class == TargetClass::kDrive || f.target.all() || f.target.index == i;
      if (!on_axis) continue;
      switch (f.kind) {
        case FaultKind::kAxisStalled:
        case FaultKind::kDriveFault: moves = false; break;
        case FaultKind::kDriveSlow: tau *= f.param(Param::kFactor); break;
        case FaultKind::kTravelReduced: {
          const double limit = f.param(Param::kAmount);
          goal = std::clamp(goal, -limit, limit);
          break;
        }
        default: break;
      }
    }
    if (!moves) continue;
    const double a = std::exp(-h / tau);
    p(i) = a * p(i) + (1.0 - a) * goal;
  }
}

bool DriveFaultInjector::command_lost(double t_s) noexcept {
  bool lost = false;
  for (std::size_t k = 0; k < faults_.size(); ++k) {
    const Fault& f = faults_[k];
    if (f.kind != FaultKind::kCommandsLost || !f.active(t_s)) continue;
    if (uniform(rngs_[k]) < f.param(Param::kFraction)) lost = true;
  }
  return lost;
}

std::string DriveFaultInjector::drive_fault(double t_s) const {
  for (const auto& f : faults_) {
    if (f.kind == FaultKind::kDriveFault && f.active(t_s)) return f.summary();
  }
  return {};
}

int DriveFaultInjector::acting(double t_s) const noexcept {
  return static_cast<int>(std::count_if(faults_.begin(), faults_.end(), [t_s](const Fault& f) { return f.active(t_s); }));
}

CosmosFaultConditions cosmos_conditions(const std::vector<Fault>& faults, double t_s) noexcept {
  CosmosFaultConditions c;
  for (const auto& f : faults) {
    if (!f.active(t_s)) continue;
    switch (f.kind) {
      case FaultKind::kCosmosDrop: c.drop = true; break;
      case FaultKind::kCosmosLate: c.late_s += f.param(Param::kDelayS); break;
      case FaultKind::kCosmosGarbage: c.garbage = true; break;
      case FaultKind::kCosmosDisconnect: c.disconnect = true; break;
      case FaultKind::kCosmosRefuse: c.refuse = true; break;
      default: break;
    }
  }
  return c;
}

CorrelatorFaultInjector::CorrelatorFaultInjector(const std::vector<Fault>& faults)
    : faults_(applied_by(faults, FaultApplier::kCorrelatorEmulator)), fired_(faults_.size(), false) {
  for (const auto& f : faults_) rngs_.emplace_back(f.seed);
  if (!faults_.empty()) garbage_rng_.seed(faults_.front().seed ^ 0x9e3779b97f4a7c15ULL);
}

const SpectrumFaults& CorrelatorFaultInjector::spectrum(double t_s) noexcept {
  spectrum_ = SpectrumFaults{};
  for (std::size_t k = 0; k < faults_.size(); ++k) {
    const Fault& f = faults_[k];
    bool fired = fired_[k];
    const bool acting = acts(f, t_s, fired);
    fired_[k] = fired;
    if (!acting) continue;
    ++spectrum_.faults_acting;
    switch (f.kind) {
      case FaultKind::kStreamGap: spectrum_.gap = true; break;
      case FaultKind::kSnrDrop: {
        const double snr = f.param(Param::kFactor);
        if (spectrum_.snr == 0.0 || snr < spectrum_.snr) spectrum_.snr = snr;
        break;
      }
      case FaultKind::kSwitchSlip: spectrum_.slip_steps += static_cast<int>(f.param(Param::kCount)); break;
      case FaultKind::kTimeGlitch:
        spectrum_.glitch = true;
        spectrum_.glitch_offset_s += f.param(Param::kOffsetS);
        break;
      default: break;
    }
  }
  return spectrum_;
}

const DatagramFaults& CorrelatorFaultInjector::datagram(double t_s) noexcept {
  datagram_ = DatagramFaults{};
  for (std::size_t k = 0; k < faults_.size(); ++k) {
    const Fault& f = faults_[k];
    if (f.instant() || !f.active(t_s)) continue;
    const bool hit = [&] {
      switch (f.kind) {
        case FaultKind::kDatagramLoss:
        case FaultKind::kDatagramReorder:
        case FaultKind::kDatagramDuplicate:
        case FaultKind::kDatagramTruncate:
        case FaultKind::kDatagramGarbage: return uniform(rngs_[k]) < f.param(Param::kFraction);
        default: return false;
      }
    }();
    if (!hit) continue;
    switch (f.kind) {
      case FaultKind::kDatagramLoss: datagram_.drop = true; break;
      case FaultKind::kDatagramReorder: datagram_.swap_with_next = true; break;
      case FaultKind::kDatagramDuplicate: datagram_.duplicate = true; break;
      case FaultKind::kDatagramTruncate: datagram_.truncate_to = static_cast<std::size_t>(f.param(Param::kCount)); break;
      case FaultKind::kDatagramGarbage: datagram_.garbage = true; break;
      default: break;
    }
  }
  return datagram_;
}

void CorrelatorFaultInjector::fill_garbage(unsigned char* data, std::size_t size) noexcept {
  for (std::size_t i = 0; i < size; ++i) data[i] = static_cast<unsigned char>(garbage_rng_() & 0xffU);
}

double FaultClock::at(std::int64_t now_ns) const noexcept {
  if (!known_) return -std::numeric_limits<double>::infinity();
  return t0_ + speed_ * static_cast<double>(now_ns - stamp_ns_) * 1e-9;
}

}  // namespace mao::scenario
