#pragma once
// An emulator of COSMOS, the Nobeyama 45 m antenna control system, for tests
// and bench runs: a TCP server speaking COSMOS's line protocol.
//
//   pushsub x|z <mm>  -> "pushsub: set x <mm> mm (x now <mm>)"  (the commanded
//                        offset, 4 decimals; the drive then follows it with a
//                        first-order response, time constant tau per axis)
//   pullwte           -> "wte: wind: <m/s> tmp: <deg C> el: <deg> time: <yymmddHHMMSS.ffffff>"
//                        (time of this machine's clock in JST = UTC + 9 h; the
//                        elevation ramps from el_start at el_rate, held within
//                        [el_min, el_max])
//   anything else     -> "error: ..." (unknown command, bad axis or value,
//                        beyond the hard limits |X| <= 48, |Z| <= 24 mm)
// Every received line is logged on stdout ("recv <conn> \"<line>\""), with each
// pushsub's step from the previous offset of that axis and a
// "limit-violation" line when an offset or step is outside the group's limits
// (travel 48 / 24 mm, 0.05 <= |step| <= 0.375 / 0.300 mm), so a test can prove
// what arrived.
//
// Fault modes (counting COSMOS requests, 1-based, over all connections):
//   drop_after N   the request N + 1 is answered by closing the connection (once)
//   drop_every N   every N-th request is answered by closing the connection
//   delay_ms D     every reply is written D ms late
//   garbage_every N  every N-th request is answered with a garbage line
// They can be changed at run time from any connection with emulator-only
// lines, answered "emu ok ..." and not counted as requests:
//   emu delay <ms> | emu garbage-every <N> | emu drop-every <N> |
//   emu drop-after <N> (counted from now) | emu reset (all faults off) |
//   emu status

#include <boost/asio/io_context.hpp>
#include <cstdint>
#include <memory>
#include <string>

namespace mao::cosmos_emulator {

struct EmulatorOptions {
  std::string bind = "127.0.0.1";
  std::uint16_t port = 11111;  // 0: any free port (see Emulator::port())
  double tau_x_s = 0.5, tau_z_s = 0.5;  // first-order time constants of the drive
  // Offsets COSMOS holds at start (mm; the drive is there too), e.g. those a
  // previous actuator run left: within the hard limits.
  double x_start_mm = 0.0, z_start_mm = 0.0;
  double el_start_deg = 45.0, el_rate_deg_s = 0.0, el_min_deg = 5.0, el_max_deg = 85.0;
  double wind_m_per_s = 2.5, temperature_c = 4.0;
  std::uint64_t drop_after = 0;     // 0: off
  std::uint64_t drop_every = 0;     // 0: off
  std::uint64_t garbage_every = 0;  // 0: off; 1: every request
  int delay_ms = 0;
};

// Throws std::invalid_argument naming the option for bad values.
void validate(const EmulatorOptions& options);

class Emulator {
 public:
  Emulator(boost::asio::io_context& io, EmulatorOptions options);  // binds and listens
  ~Emulator();
  std::uint16_t port() const;  // the port actually bound
  void stop();

  class Impl;

 private:
  std::shared_ptr<Impl> impl_;
};

}  // namespace mao::cosmos_emulator
