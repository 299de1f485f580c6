#pragma once
// CosmosDrive: the DriveBackend that moves the Nobeyama 45 m subreflector
// through COSMOS (pushsub x / pushsub z), and reads the weather and elevation
// (pullwte) for the service to publish.
//
// Contract, per DriveBackend call:
// - set_target(target): target in the profile's length unit and axis order;
//   axes are mapped by name ("X", "Z", any case), never by index. The target
//   is converted to mm (mm_per_unit = 1000 x metres_per_unit), limited by a
//   cosmos::OffsetLimiter (travel clamp, step_max clamp, below-step_min skip;
//   the tighter of the profile's and COSMOS's limits), and only the axes that
//   change are sent, X before Z. One command is in flight at a time; a target
//   that arrives meanwhile waits, and a newer one replaces it (counted as
//   superseded): the latest target wins. Non-finite or wrongly sized targets
//   are refused (counted, logged). Dry run: the same limiting, logged and
//   counted, and nothing is sent.
// - target(): the last offsets COSMOS confirmed with "set x"/"set z", in the
//   profile's unit and order. In dry run it stays at the last confirmed
//   offsets. NaN while the offsets are unknown (below).
// Offsets at start: COSMOS gives no read-back, so the drive never assumes
// zero. It restores the offsets last confirmed from the state file
// (cosmos_offsets_file.hpp; written atomically on every confirmation) and
// moves from there within the limits. With no state file, or one that cannot
// be read, is corrupt, is another telescope's or holds offsets beyond travel,
// the offsets are UNKNOWN: nothing is sent (targets are counted as
// held_unknown, also in dry run), trouble() says so and how to confirm, and
// position() / target() are NaN, until an operator confirms the offsets COSMOS
// holds (confirm_offsets, CMD_CONFIRM_OFFSETS), which are then written to the
// state file. assume_zero (a fresh emulator) takes 0, 0 as such a
// confirmation at start, logged as an assumption and written to the file.
// A confirmation that cannot be written to the state file is an error: the
// drive then sends nothing (trouble() names the file and the error) and
// retries the write once a second, so the file never lags what COSMOS holds
// by more than the exchange in flight.
// - position(): MODELLED, not measured: COSMOS gives no read-back of the
//   cylinders, so this is the first-order response (the profile's time
//   constants, T dp/dt + p = target()) following the confirmed offsets,
//   integrated in advance(dt).
// - advance(dt): integrates the model; sends a waiting target when the link
//   is free and polls pullwte every weather_interval_s (also in dry run: it
//   is read-only). Call it regularly (the actuator's tick does).
// - trouble(): "" while the link is connected and the last exchange
//   succeeded; else the link state or the failed exchange, with the error
//   text. It clears by itself when COSMOS answers again (the client
//   reconnects with backoff; pullwte keeps probing) - an answer, not a
//   connection: after a failure a new connection is trouble until COSMOS
//   has replied on it.
// After a failed exchange the limiter is re-based on the confirmed offsets
// (the unconfirmed command may or may not have been applied; the next step is
// then at most 2 x step_max from what COSMOS holds).
// Threading. Without a dispatcher (tests): every call on the io_context's
// thread, or with that context not running. With the service's dispatcher
// (the actuator; dds_layer/events.hpp): calls may come from any thread under
// its lock (the command handler runs on Cyclone's thread); the CosmosClient
// is only touched on the io_context's thread (a target set elsewhere is
// posted there), every completion of the client runs under the dispatcher,
// and the status seen from other threads is the copy taken on the io thread.

#include <Eigen/Dense>
#include <boost/asio/io_context.hpp>
#include <chrono>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "control/first_order_plant.hpp"
#include "control/telescope_profile.hpp"
#include "cosmos/limits.hpp"
#include "cosmos_net/cosmos_client.hpp"
#include "dds_layer/events.hpp"
#include "node/drive_backend.hpp"

namespace mao::services {

struct CosmosDriveOptions {
  cosmos_net::ClientOptions client;  // host, port, timeouts, backoff, set tolerance
  bool dry_run = false;
  double weather_interval_s = 1.0;   // pullwte period, s; 0: never poll
  // Connect at construction; false: not until set_link(true) (the actuator
  // opens the link once it may talk to COSMOS: done listening, not in FAULT).
  bool link_at_start = true;
  // An exchange unanswered this long is trouble (shown before it times out).
  double late_reply_s = 0.2;
  // The service's dispatcher (Dispatcher::of the io_context): completions
  // run under it. nullptr: single-threaded use.
  dds_layer::Dispatcher* dispatcher = nullptr;
  std::string state_file;                  // required: the COSMOS offsets (cosmos_offsets_file.hpp)
  std::string telescope_id = "nobeyama45m";  // written into the state file and checked on reading it
  bool assume_zero = false;                // COSMOS holds 0, 0 at start (a fresh emulator): logged, persisted
  // How to confirm, in trouble() while the offsets are unknown.
  std::string confirm_hint = "maoctl confirm-offsets actuator";
};

struct TimedWeather {
  cosmos::Weather weather;  // wind m/s, temperature deg C, elevation deg, COSMOS time (UTC ns)
  std::chrono::steady_clock::time_point received;
};

struct CosmosDriveStatus {
  cosmos_net::LinkStatus link;  // state, last link/parse error, client counters
  bool dry_run = false;
  std::uint64_t targets = 0;          // set_target calls
  std::uint64_t targets_refused = 0;  // non-finite or wrong size
  std::uint64_t superseded = 0;       // waiting targets replaced by a newer one
  std::uint64_t commands_sent = 0;    // pushsub requests (one or both axes)
  std::uint64_t commands_confirmed = 0;
  std::uint64_t commands_failed = 0;
  std::uint64_t dry_run_commands = 0;  // commands computed but not sent
  std::uint64_t weather_polls = 0, weather_errors = 0;
  std::uint64_t held_unknown = 0;      // targets not sent: offsets unknown or not persisted
  std::uint64_t state_writes = 0, state_write_errors = 0;
  bool offsets_known = false;
  cosmos::AxisLimitCounts x_limits, z_limits;
  double confirmed_x_mm = 0.0, confirmed_z_mm = 0.0;
  std::string last_error;  // of this drive (refused target, failed command or poll)
  std::optional<TimedWeather> weather;
};

class CosmosDrive final : public node::DriveBackend {
 public:
  // metres_per_unit: of profile.length_unit (config::metres_per_unit). Throws
  // std::invalid_argument unless the profile has exactly the axes X and Z, for
  // bad client options / limits, no state file, or (assume_zero) a state file
  // that cannot be written. Starts connecting (on io's thread) unless
  // options.link_at_start is false.
  CosmosDrive(boost::asio::io_context& io, const control::TelescopeProfile& profile, double metres_per_unit,
              CosmosDriveOptions options);
  ~CosmosDrive() override;
  CosmosDrive(const CosmosDrive&) = delete;
  CosmosDrive& operator=(const CosmosDrive&) = delete;

  void set_target(const Eigen::VectorXd& target) override;
  void advance(double dt_s) override;
  const Eigen::VectorXd& position() const override { return offsets_known_ ? plant_.position() : unknown_; }
  const Eigen::VectorXd& target() const override { return offsets_known_ ? target_ : unknown_; }
  const char* kind() const noexcept override;
  // The offsets last sent (or confirmed, after a failure): holding sends
  // nothing new, and does not undo a command still in flight.
  Eigen::VectorXd hold_point() const override;
  std::string trouble() const override;
  std::string detail() const override;
  bool set_dry_run(bool on) override;
  void set_weather_sink(WeatherSink sink) override { weather_sink_ = std::move(sink); }
  // Opens (connect, keep up) or closes the COSMOS link; closed, nothing is
  // sent or polled and the closed link is not trouble (it is by choice).
  void set_link(bool allowed) override;
  // offsets: what COSMOS holds now (profile unit and order). Refused (with
  // the reason, nothing changed) while a pushsub is in flight, beyond the
  // travel limits, or when the state file cannot be written.
  std::string confirm_offsets(const Eigen::VectorXd& offsets) override;
  bool offsets_known() const noexcept { return offsets_known_; }

  bool dry_run() const noexcept { return dry_run_; }
  // The latest pullwte reply that parsed, and when it arrived.
  const std::optional<TimedWeather>& weather() const noexcept { return weather_; }
  CosmosDriveStatus status() const;
  void stop();  // closes the link; nothing more is sent

 private:
  void pump();
  void on_sent(const cosmos_net::OffsetsResult& result);
  void update_target();
  // COSMOS holds (x, z) mm: the limiter, target and model start there.
  void set_known(double x_mm, double z_mm);
  // Writes the confirmed offsets to the state file; false (and trouble) if it failed.
  bool persist();
  bool persist(double x_mm, double z_mm);
  std::string offsets_trouble() const;
  bool on_link_thread() const;
  cosmos_net::LinkStatus link_status() const;
  void post_pump();
  // Wraps a client completion: runs under the dispatcher, and not after destruction.
  template <class F>
  auto locked(F f);

  double mm_per_unit_;
  Eigen::Index x_index_ = 0, z_index_ = 1;
  CosmosDriveOptions options_;
  cosmos::OffsetLimiter limiter_;
  boost::asio::io_context& io_;
  cosmos_net::CosmosClient client_;
  control::FirstOrderPlant plant_;  // the modelled drive, profile unit
  Eigen::VectorXd target_;          // confirmed offsets, profile unit
  cosmos_net::LinkStatus link_;     // copy taken on the io thread
  std::string exchange_error_;      // of the last pullwte; "" if it succeeded
  std::string command_error_;       // of the last pushsub; "" once one is confirmed
  std::uint64_t answered_connects_ = 0;  // the link's connects at the last exchange COSMOS answered
  std::chrono::steady_clock::time_point exchange_started_{};  // of the exchange in flight
  bool pump_posted_ = false;
  WeatherSink weather_sink_;
  bool dry_run_;
  bool link_open_ = false;          // set_link / link_at_start
  bool pending_ = false, in_flight_ = false, pushsub_in_flight_ = false;
  bool offsets_known_ = false;
  std::string offsets_problem_;  // why unknown (the state file's problem)
  std::string persist_error_;    // of the last state file write; "" if it succeeded
  std::chrono::steady_clock::time_point next_persist_retry_;
  std::string axis_order_;       // the profile's axis names, e.g. "Z,X"
  std::string confirm_form_;     // maoctl's --offsets by those names, e.g. "Z=<m>,X=<m>"
  Eigen::VectorXd unknown_;      // NaN: position / target while the offsets are unknown
  double desired_x_mm_ = 0.0, desired_z_mm_ = 0.0;
  double confirmed_x_mm_ = 0.0, confirmed_z_mm_ = 0.0;
  std::chrono::steady_clock::time_point next_weather_;
  std::optional<TimedWeather> weather_;
  CosmosDriveStatus counts_;  // the counters part
  std::shared_ptr<int> alive_ = std::make_shared<int>(0);  // callbacks check it after destruction
};

}  // namespace mao::services
