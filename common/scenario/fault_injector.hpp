#pragma once
// The semantics of the faults in one pure place (Eigen + std): what a fault
// does to one EPL sample, to the elevation, to one drive step and to one
// command. The batch simulator (common/sim) and the services' simulated parts
// (the sensor bridge's simulated source, the actuator's simulated drive, the
// scenario player's elevation) call exactly these, so mao-sim predicts the
// distributed run for a seed (README, "Faults in scenario files").
//
// Time is the scenario's clock t_s (the batch simulator's t; in the services,
// the player's clock as carried by mao_fault, FaultClock). A fault acts on
// samples with start_s <= t_s < end_s; an instant kind acts on the first
// sample at t_s >= start_s (once; again only if the clock goes back before
// start_s, as when the player loops).
//
// Overlapping windows compose in the scenario file's order, each fault
// applied to the sample as the previous ones left it: two biases add, a
// drift on a biased feed drifts from the biased value, a frozen feed repeats
// the value it was published with before its window (faults included), a
// feed marked invalid stays invalid whatever follows, a dropped or silenced
// sample is dropped, delays and time offsets add.
//
// Randomness (noise, fractions, spike probability, jitter) comes from one
// generator per fault seeded with its seed, drawn once per sample (or
// command) the fault acts on, so a run is reproducible for its seeds.
// apply()/step() do not allocate, throw or log.

#include <Eigen/Dense>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "scenario/fault.hpp"

namespace mao::scenario {

// What the faults did to one EPL sample besides its values.
struct EplFaultEffect {
  bool publish = true;            // false: the sample is not published (dropped, silent)
  double delay_s = 0.0;           // published this long after it was measured (stamped with its measurement time)
  double time_offset_s = 0.0;     // added to its source time
  bool new_incarnation = false;   // from this sample on: a new writer incarnation, sequence from 1
  int faults_acting = 0;          // faults that acted on this sample (0: untouched)
};

class EplFaultInjector {
 public:
  // Keeps the faults applied to EPL samples (applied_by() == kEplSource);
  // radiators: m. Throws std::invalid_argument for a target beyond m.
  EplFaultInjector(const std::vector<Fault>& faults, Eigen::Index radiators);
  EplFaultInjector() = default;

  // Faults kept (in file order).
  const std::vector<Fault>& faults() const noexcept { return faults_; }
  bool empty() const noexcept { return faults_.empty(); }

  // Applies the faults acting at t_s to the sample: y (m, profile unit; the
  // measurement y = M p + g_true + w + n), valid (m), g_true (m: the true
  // homology term in y, for homology-wrong-model).
  const EplFaultEffect& apply(double t_s, Eigen::Ref<Eigen::VectorXd> y,
                              Eigen::Ref<Eigen::Matrix<bool, Eigen::Dynamic, 1>> valid,
                              const Eigen::Ref<const Eigen::VectorXd>& g_true) noexcept;

 private:
  struct State {
    std::mt19937_64 rng;
    Eigen::VectorXd frozen;     // feed-frozen: the values repeated (m)
    bool was_active = false;    // acted on the previous sample
    bool fired = false;         // instant kinds
    std::uint64_t samples = 0;  // samples in the window (feed-spikes every N)
  };
  std::vector<Fault> faults_;
  std::vector<State> states_;
  Eigen::VectorXd last_y_;  // the last sample's values as published (m)
  bool have_last_ = false;
  EplFaultEffect effect_;
};

// The elevation-jump faults at t_s: degrees to add to the elevation.
double elevation_offset_deg(const std::vector<Fault>& faults, double t_s) noexcept;

// The drive's condition and one exact step of the first-order axes
// T_i dp_i/dt + p_i = target_i under the drive faults (axis-stalled,
// drive-slow, travel-reduced, drive-fault, commands-lost).
class DriveFaultInjector {
 public:
  // Keeps the faults applied to the drive (applied_by() == kDrive); axes: n.
  // time_constants_s: the drive's own T (n). Throws std::invalid_argument
  // for a target beyond n or a bad time constant.
  DriveFaultInjector(const std::vector<Fault>& faults, const Eigen::VectorXd& time_constants_s);
  DriveFaultInjector() = default;

  const std::vector<Fault>& faults() const noexcept { return faults_; }
  bool empty() const noexcept { return faults_.empty(); }

  // Advances p over h seconds following `target` (held), with the faults
  // acting at t_s: a stalled axis or a drive in FAULT does not move, a slow
  // one has T x factor, a reduced travel clamps the target the axis can
  // reach (the mechanics stop there). Without a fault acting this is exactly
  // control::FirstOrderPlant's step (a = exp(-h / T)).
  void step(double t_s, Eigen::Ref<Eigen::VectorXd> p, const Eigen::Ref<const Eigen::VectorXd>& target,
            double h) noexcept;

  // Whether the command arriving at t_s is lost before the drive
  // (commands-lost; draws from its generator when acting).
  bool command_lost(double t_s) noexcept;

  // A drive-fault acting at t_s: its summary, else "".
  std::string drive_fault(double t_s) const;
  // Faults acting at t_s (for status details).
  int acting(double t_s) const noexcept;

 private:
  std::vector<Fault> faults_;
  std::vector<std::mt19937_64> rngs_;
  Eigen::VectorXd time_constants_s_;
};

// mao-cosmos-emulator's condition at t_s (cosmos-* faults; overlapping ones
// combine: any drop / garbage / disconnect / refuse, the delays add).
struct CosmosFaultConditions {
  bool drop = false;        // answer every request by closing the connection
  bool garbage = false;     // answer every request with a garbage line
  bool disconnect = false;  // close every connection, and new ones at once
  bool refuse = false;      // answer pushsub "error: ..."
  double late_s = 0.0;      // reply this late
  bool any() const noexcept { return drop || garbage || disconnect || refuse || late_s > 0.0; }
};
CosmosFaultConditions cosmos_conditions(const std::vector<Fault>& faults, double t_s) noexcept;

// mao-correlator-emulator's faults (the correlator path), per spectrum and
// per datagram.
struct SpectrumFaults {
  bool gap = false;              // send nothing
  double snr = 0.0;              // > 0: synthesize at this SNR (the lowest of the snr-drop faults acting)
  int slip_steps = 0;            // the switch this many steps ahead of the pattern
  bool glitch = false;           // send this spectrum again, stamped glitch_offset_s later
  double glitch_offset_s = 0.0;
  int faults_acting = 0;
};
struct DatagramFaults {
  bool drop = false, duplicate = false, garbage = false, swap_with_next = false;
  std::size_t truncate_to = 0;   // > 0: send only this many bytes
};

class CorrelatorFaultInjector {
 public:
  // Keeps the correlator-path faults (applied_by() == kCorrelatorEmulator).
  explicit CorrelatorFaultInjector(const std::vector<Fault>& faults);
  CorrelatorFaultInjector() = default;
  bool empty() const noexcept { return faults_.empty(); }
  const std::vector<Fault>& faults() const noexcept { return faults_; }

  // The spectrum at scenario time t_s (a time-glitch fires once).
  const SpectrumFaults& spectrum(double t_s) noexcept;
  // One datagram of the spectrum at t_s (draws from each acting fault's generator).
  const DatagramFaults& datagram(double t_s) noexcept;
  // Random bytes for a garbage datagram.
  void fill_garbage(unsigned char* data, std::size_t size) noexcept;

 private:
  std::vector<Fault> faults_;
  std::vector<std::mt19937_64> rngs_;
  std::vector<bool> fired_;
  std::mt19937_64 garbage_rng_{1};
  SpectrumFaults spectrum_;
  DatagramFaults datagram_;
};

// The scenario's clock in a service, from the newest mao_fault sample: the
// player's scenario time t0 at its wall-clock stamp, advancing at `speed`
// scenario seconds per second (0 while the player's clock is held).
class FaultClock {
 public:
  void anchor(double scenario_time_s, double speed, std::int64_t stamp_ns) noexcept {
    t0_ = scenario_time_s;
    speed_ = speed;
    stamp_ns_ = stamp_ns;
    known_ = true;
  }
  bool known() const noexcept { return known_; }
  // The scenario time at now_ns (-inf when no anchor yet: no fault acts).
  double at(std::int64_t now_ns) const noexcept;

 private:
  double t0_ = 0.0, speed_ = 0.0;
  std::int64_t stamp_ns_ = 0;
  bool known_ = false;
};

}  // namespace mao::scenario
