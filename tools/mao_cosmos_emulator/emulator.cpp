#include "emulator.hpp"

#include <boost/asio/buffers_iterator.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/read_until.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/streambuf.hpp>
#include <boost/asio/write.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <set>
#include <sstream>
#include <stdexcept>

#include "cosmos/limits.hpp"
#include "cosmos/protocol.hpp"

namespace mao::cosmos_emulator {

namespace asio = boost::asio;
using tcp = asio::ip::tcp;
using boost::system::error_code;

void validate(const EmulatorOptions& o) {
  const auto positive = [](double v, const char* name) {
    if (!std::isfinite(v) || v <= 0.0) throw std::invalid_argument(std::string(name) + " " + std::to_string(v) + ": must be > 0");
  };
  positive(o.tau_x_s, "--tau-x");
  positive(o.tau_z_s, "--tau-z");
  if (!(o.el_min_deg >= 0.0 && o.el_min_deg <= o.el_max_deg && o.el_max_deg <= 90.0)) {
    throw std::invalid_argument("--el-min " + std::to_string(o.el_min_deg) + " / --el-max " +
                                std::to_string(o.el_max_deg) + ": need 0 <= min <= max <= 90");
  }
  if (!std::isfinite(o.el_start_deg) || !std::isfinite(o.el_rate_deg_s)) throw std::invalid_argument("--el-start / --el-rate must be finite");
  if (!(o.wind_m_per_s >= 0.0 && o.wind_m_per_s <= 100.0)) throw std::invalid_argument("--wind must be in 0 .. 100 m/s");
  if (!(o.temperature_c >= -60.0 && o.temperature_c <= 60.0)) throw std::invalid_argument("--temperature must be in -60 .. 60 deg C");
  if (!(std::abs(o.x_start_mm) <= cosmos::kCosmosLimitsX.travel_mm)) {
    throw std::invalid_argument("--x-start " + std::to_string(o.x_start_mm) + ": must be within +-48 mm");
  }
  if (!(std::abs(o.z_start_mm) <= cosmos::kCosmosLimitsZ.travel_mm)) {
    throw std::invalid_argument("--z-start " + std::to_string(o.z_start_mm) + ": must be within +-24 mm");
  }
  if (o.delay_ms < 0) throw std::invalid_argument("--delay-ms " + std::to_string(o.delay_ms) + ": must be >= 0");
}

namespace {

void log_line(const std::string& s) { std::cout << s << std::endl; }  // flushed: tests read it while we run

// "yymmddHHMMSS.ffffff" of a UTC instant, in JST.
std::string jst_stamp(std::chrono::system_clock::time_point utc) {
  using namespace std::chrono;
  const auto jst = time_point_cast<microseconds>(utc) + hours{9};
  const auto day = floor<days>(jst);
  const year_month_day ymd{day};
  const hh_mm_ss<microseconds> tod{jst - day};
  char buf[32];
  std::snprintf(buf, sizeof buf, "%02d%02u%02u%02d%02d%02d.%06lld", static_cast<int>(ymd.year()) % 100,
                static_cast<unsigned>(ymd.month()), static_cast<unsigned>(ymd.day()), static_cast<int>(tod.hours().count()),
                static_cast<int>(tod.minutes().count()), static_cast<int>(tod.seconds().count()),
                static_cast<long long>(tod.subseconds().count()));
  return buf;
}

std::string fixed(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

}  // namespace

class Emulator::Impl : public std::enable_shared_from_this<Impl> {
 public:
  Impl(asio::io_context& io, EmulatorOptions o)
      : io_(io), opt_(std::move(o)), acceptor_(io), start_(std::chrono::steady_clock::now()), last_update_(start_) {
    validate(opt_);
    const tcp::endpoint ep(asio::ip::make_address(opt_.bind), opt_.port);
    acceptor_.open(ep.protocol());
    acceptor_.set_option(tcp::acceptor::reuse_address(true));
    acceptor_.bind(ep);
    acceptor_.listen();
    drop_at_ = opt_.drop_after > 0 ? opt_.drop_after + 1 : 0;
    target_x_ = pos_x_ = cosmos::quantise_mm(opt_.x_start_mm);
    target_z_ = pos_z_ = cosmos::quantise_mm(opt_.z_start_mm);
  }

  void start() { accept(); }
  std::uint16_t port() const { return acceptor_.local_endpoint().port(); }

  void stop() {
    error_code ignored;
    acceptor_.close(ignored);
    for (const auto& s : sessions_) s->close();
    sessions_.clear();
  }

 private:
  struct Session : std::enable_shared_from_this<Session> {
    Session(tcp::socket s, int session_id, std::shared_ptr<Impl> server)
        : socket(std::move(s)), timer(socket.get_executor()), buf(4096), id(session_id), owner_ptr(std::move(server)), owner(*owner_ptr) {}
    void close() {
      error_code ignored;
      socket.shutdown(tcp::socket::shutdown_both, ignored);
      socket.close(ignored);
      timer.cancel();
    }
    void read() {
      auto self = shared_from_this();
      asio::async_read_until(socket, buf, '\n', [self](const error_code& ec, std::size_t n) {
        if (ec) {
          if (ec != asio::error::operation_aborted) log_line("conn " + std::to_string(self->id) + " closed: " + ec.message());
          self->owner.sessions_.erase(self);
          return;
        }
        std::string line(asio::buffers_begin(self->buf.data()), asio::buffers_begin(self->buf.data()) + static_cast<std::ptrdiff_t>(n));
        self->buf.consume(n);
        line.pop_back();
        if (!line.empty() && line.back() == '\r') line.pop_back();
        self->owner.handle(self, line);
      });
    }
    void reply(const std::string& text, int delay_ms) {
      auto self = shared_from_this();
      auto out = std::make_shared<std::string>(text + "\n");
      const auto write = [self, out] {
        asio::async_write(self->socket, asio::buffer(*out), [self, out](const error_code& ec, std::size_t) {
          if (ec) {
            log_line("conn " + std::to_string(self->id) + " reply not written: " + ec.message());
            return;
          }
          log_line("send " + std::to_string(self->id) + " \"" + cosmos::quote_reply(*out) + "\"");
          self->read();
        });
      };
      if (delay_ms <= 0) {
        write();
        return;
      }
      timer.expires_after(std::chrono::milliseconds(delay_ms));
      timer.async_wait([write](const error_code& ec) {
        if (!ec) write();
      });
    }
    tcp::socket socket;
    asio::steady_timer timer;
    asio::streambuf buf;
    int id;
    std::shared_ptr<Impl> owner_ptr;  // the cycle is broken by Impl::stop() clearing sessions_
    Impl& owner;
  };

  void accept() {
    auto self = shared_from_this();
    acceptor_.async_accept([self](const error_code& ec, tcp::socket socket) {
      if (ec) return;  // closed
      auto s = std::make_shared<Session>(std::move(socket), ++self->next_id_, self);
      self->sessions_.insert(s);
      log_line("conn " + std::to_string(s->id) + " accepted");
      s->read();
      self->accept();
    });
  }

  // First-order drive: p += (target - p) (1 - exp(-dt / tau)), exact between requests.
  void update_drive() {
    const auto now = std::chrono::steady_clock::now();
    const double dt = std::chrono::duration<double>(now - last_update_).count();
    last_update_ = now;
    pos_x_ += (target_x_ - pos_x_) * (1.0 - std::exp(-dt / opt_.tau_x_s));
    pos_z_ += (target_z_ - pos_z_) * (1.0 - std::exp(-dt / opt_.tau_z_s));
  }

  double elevation() const {
    const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    return std::clamp(opt_.el_start_deg + opt_.el_rate_deg_s * t, opt_.el_min_deg, opt_.el_max_deg);
  }

  std::string status_text() {
    update_drive();
    std::ostringstream s;
    s << "emu ok requests " << requests_ << " pushsub " << pushsubs_ << " violations " << violations_
      << " target_x " << fixed(target_x_, 4) << " target_z " << fixed(target_z_, 4) << " x " << fixed(pos_x_, 4)
      << " z " << fixed(pos_z_, 4) << " el " << fixed(elevation(), 4) << " delay_ms " << opt_.delay_ms
      << " garbage_every " << opt_.garbage_every << " drop_every " << opt_.drop_every << " drop_at " << drop_at_;
    return s.str();
  }

  std::string emu_command(std::istringstream& in) {
    std::string what;
    in >> what;
    long long n = -1;
    if (what == "status") return status_text();
    if (what == "reset") {
      opt_.delay_ms = 0;
      opt_.garbage_every = opt_.drop_every = 0;
      drop_at_ = 0;
      return "emu ok reset";
    }
    if (!(in >> n) || n < 0) return "error: emu " + what + ": expected a number >= 0";
    if (what == "delay") {
      opt_.delay_ms = static_cast<int>(n);
    } else if (what == "garbage-every") {
      opt_.garbage_every = static_cast<std::uint64_t>(n);
    } else if (what == "drop-every") {
      opt_.drop_every = static_cast<std::uint64_t>(n);
    } else if (what == "drop-after") {
      drop_at_ = n > 0 ? requests_ + static_cast<std::uint64_t>(n) + 1 : 0;
    } else {
      return "error: unknown emu command '" + what + "'";
    }
    return "emu ok " + what + " " + std::to_string(n);
  }

  std::string pushsub(std::istringstream& in) {
    std::string axis, value, extra;
    in >> axis >> value >> extra;
    if ((axis != "x" && axis != "z") || value.empty() || !extra.empty()) {
      return "error: usage: pushsub x|z <mm>";
    }
    char* end = nullptr;
    const double v = std::strtod(value.c_str(), &end);
    if (end == value.c_str() || *end != '\0' || !std::isfinite(v)) return "error: pushsub " + axis + ": bad value '" + value + "'";
    const bool is_x = axis == "x";
    const auto& lim = is_x ? cosmos::kCosmosLimitsX : cosmos::kCosmosLimitsZ;
    const double previous = is_x ? target_x_ : target_z_;
    const double step = v - previous;
    log_line("pushsub " + axis + " " + fixed(v, 4) + " step " + fixed(step, 4));
    constexpr double kEps = 1e-9;
    if (std::abs(v) > lim.travel_mm + kEps || std::abs(step) > lim.step_max_mm + kEps ||
        std::abs(step) < lim.step_min_mm - kEps) {
      ++violations_;
      log_line("limit-violation pushsub " + axis + " " + fixed(v, 4) + " step " + fixed(step, 4));
    }
    if (std::abs(v) > lim.travel_mm + kEps) {
      return "error: pushsub " + axis + " " + value + ": beyond the hard limit " + fixed(lim.travel_mm, 0) + " mm";
    }
    update_drive();
    ++pushsubs_;
    (is_x ? target_x_ : target_z_) = v;
    return "pushsub: set " + axis + " " + fixed(v, 4) + " mm (" + axis + " now " + fixed(is_x ? pos_x_ : pos_z_, 4) + ")";
  }

  void handle(const std::shared_ptr<Session>& s, const std::string& line) {
    log_line("recv " + std::to_string(s->id) + " \"" + cosmos::quote_reply(line) + "\"");
    std::istringstream in(line);
    std::string cmd;
    in >> cmd;
    if (cmd == "emu") {
      const std::string r = emu_command(in);
      log_line("emu " + r);
      s->reply(r, 0);
      return;
    }
    const std::uint64_t k = ++requests_;
    if ((drop_at_ != 0 && k == drop_at_) || (opt_.drop_every != 0 && k % opt_.drop_every == 0)) {
      if (k == drop_at_) drop_at_ = 0;
      log_line("fault drop conn " + std::to_string(s->id) + " at request " + std::to_string(k));
      s->close();
      sessions_.erase(s);
      return;
    }
    std::string r;
    if (cmd == "pushsub") {
      r = pushsub(in);
    } else if (cmd == "pullwte") {
      r = "wte: wind: " + fixed(opt_.wind_m_per_s, 2) + " tmp: " + fixed(opt_.temperature_c, 2) + " el: " +
          fixed(elevation(), 4) + " time: " + jst_stamp(std::chrono::system_clock::now());
    } else {
      r = "error: unknown command '" + cosmos::quote_reply(cmd, 40) + "'";
    }
    if (opt_.garbage_every != 0 && k % opt_.garbage_every == 0) {
      log_line("fault garbage at request " + std::to_string(k));
      r = std::string("#~%@ set x ?\x01? gar\x7f" "bled");
    }
    if (opt_.delay_ms > 0) log_line("fault delay " + std::to_string(opt_.delay_ms) + " ms at request " + std::to_string(k));
    s->reply(r, opt_.delay_ms);
  }

  asio::io_context& io_;
  EmulatorOptions opt_;
  tcp::acceptor acceptor_;
  std::set<std::shared_ptr<Session>> sessions_;
  int next_id_ = 0;
  std::uint64_t requests_ = 0, pushsubs_ = 0, violations_ = 0, drop_at_ = 0;
  double target_x_ = 0.0, target_z_ = 0.0, pos_x_ = 0.0, pos_z_ = 0.0;
  std::chrono::steady_clock::time_point start_, last_update_;
};

Emulator::Emulator(boost::asio::io_context& io, EmulatorOptions options)
    : impl_(std::make_shared<Impl>(io, std::move(options))) {
  impl_->start();
}
Emulator::~Emulator() { impl_->stop(); }
std::uint16_t Emulator::port() const { return impl_->port(); }
void Emulator::stop() { impl_->stop(); }

}  // namespace mao::cosmos_emulator
