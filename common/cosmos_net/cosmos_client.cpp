#include "cosmos_net/cosmos_client.hpp"

#include <boost/asio/buffers_iterator.hpp>
#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/read_until.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/streambuf.hpp>
#include <boost/asio/write.hpp>
#include <cmath>
#include <spdlog/spdlog.h>
#include <stdexcept>
#include <vector>

namespace mao::cosmos_net {

namespace asio = boost::asio;
using tcp = asio::ip::tcp;
using boost::system::error_code;

const char* to_string(LinkState state) noexcept {
  switch (state) {
    case LinkState::kDisconnected: return "disconnected";
    case LinkState::kConnecting: return "connecting";
    case LinkState::kConnected: return "connected";
    case LinkState::kBackingOff: return "backing-off";
  }
  return "?";
}

namespace {

ClientOptions validated(ClientOptions o) {
  const auto bad = [](const std::string& what) { throw std::invalid_argument("COSMOS client: " + what); };
  if (o.host.empty()) bad("host is empty");
  if (o.port == 0) bad("port 0");
  if (o.connect_timeout.count() <= 0) bad("connect timeout " + std::to_string(o.connect_timeout.count()) + " ms must be > 0");
  if (o.exchange_timeout.count() <= 0) bad("exchange timeout " + std::to_string(o.exchange_timeout.count()) + " ms must be > 0");
  if (o.backoff_initial.count() <= 0) bad("initial backoff " + std::to_string(o.backoff_initial.count()) + " ms must be > 0");
  if (o.backoff_max < o.backoff_initial) {
    bad("maximum backoff " + std::to_string(o.backoff_max.count()) + " ms is below the initial " +
        std::to_string(o.backoff_initial.count()) + " ms");
  }
  if (!std::isfinite(o.set_tolerance_mm) || o.set_tolerance_mm < 0.0) {
    bad("set tolerance " + std::to_string(o.set_tolerance_mm) + " mm must be finite and >= 0");
  }
  if (o.max_reply_bytes < 64) bad("max reply bytes " + std::to_string(o.max_reply_bytes) + " must be >= 64");
  return o;
}

std::string command_text(const cosmos::Command& c) { return c.line.substr(0, c.line.size() - 1); }

}  // namespace

class CosmosClient::Impl : public std::enable_shared_from_this<Impl> {
 public:
  Impl(asio::io_context& io, ClientOptions options)
      : io_(io),
        opt_(validated(std::move(options))),
        socket_(io),
        resolver_(io),
        connect_timer_(io),
        backoff_timer_(io),
        exchange_timer_(io),
        buf_(opt_.max_reply_bytes),
        backoff_(opt_.backoff_initial) {}

  void start() {
    if (running_) return;
    running_ = true;
    connect();
  }

  void stop() {
    const bool was = running_;
    running_ = false;
    close_all();
    finish_op("stopped");
    state_ = LinkState::kDisconnected;
    if (was) spdlog::info("COSMOS {}:{}: stopped", opt_.host, opt_.port);
  }

  bool idle() const noexcept { return running_ && state_ == LinkState::kConnected && !op_; }

  void send_offsets(std::optional<double> x, std::optional<double> z, OffsetsCallback cb) {
    Op op;
    op.offsets_cb = std::move(cb);
    std::string refuse = refusal();
    if (!x && !z) refuse = "no offset to send";
    try {
      if (x) op.steps.push_back({cosmos::Axis::kX, false, cosmos::make_pushsub(cosmos::Axis::kX, *x)});
      if (z) op.steps.push_back({cosmos::Axis::kZ, false, cosmos::make_pushsub(cosmos::Axis::kZ, *z)});
    } catch (const cosmos::CommandError& e) {
      refuse = e.what();
    }
    if (!refuse.empty()) {
      ++counters_.refused;
      complete(std::move(op), refuse);
      return;
    }
    begin(std::move(op));
  }

  void poll_weather(WeatherCallback cb) {
    Op op;
    op.weather_cb = std::move(cb);
    op.steps.push_back({cosmos::Axis::kX, true, cosmos::make_pullwte()});
    const std::string refuse = refusal();
    if (!refuse.empty()) {
      ++counters_.refused;
      complete(std::move(op), refuse);
      return;
    }
    begin(std::move(op));
  }

  LinkStatus status() const { return LinkStatus{state_, last_error_, counters_, next_backoff_}; }
  const ClientOptions& options() const noexcept { return opt_; }

 private:
  struct Step {
    cosmos::Axis axis;
    bool weather;
    cosmos::Command command;
  };
  struct Op {
    std::vector<Step> steps;
    std::size_t next = 0;
    OffsetsCallback offsets_cb;
    WeatherCallback weather_cb;
    OffsetsResult offsets;
    WeatherResult weather;
  };

  std::string where() const { return opt_.host + ":" + std::to_string(opt_.port); }

  std::string refusal() const {
    if (!running_) return "COSMOS client stopped";
    if (state_ != LinkState::kConnected) {
      return std::string("not connected to COSMOS ") + where() + " (" + to_string(state_) +
             (last_error_.empty() ? "" : ", last error: " + last_error_) + ")";
    }
    if (op_) return "busy: an exchange with COSMOS is in flight";
    return "";
  }

  void connect() {
    state_ = LinkState::kConnecting;
    const auto gen = ++gen_;
    auto self = shared_from_this();
    connect_timer_.expires_after(opt_.connect_timeout);
    connect_timer_.async_wait([self, gen](const error_code& ec) {
      if (ec || gen != self->gen_) return;
      self->connect_failed("connect to COSMOS " + self->where() + ": no connection within " +
                           std::to_string(self->opt_.connect_timeout.count()) + " ms");
    });
    resolver_.async_resolve(opt_.host, std::to_string(opt_.port), tcp::resolver::numeric_service,
                            [self, gen](const error_code& ec, const tcp::resolver::results_type& results) {
                              if (gen != self->gen_) return;
                              if (ec) {
                                self->connect_failed("resolve COSMOS host " + self->opt_.host + ": " + ec.message());
                                return;
                              }
                              asio::async_connect(self->socket_, results,
                                                  [self, gen](const error_code& cec, const tcp::endpoint&) {
                                                    if (gen != self->gen_) return;
                                                    if (cec) {
                                                      self->connect_failed("connect to COSMOS " + self->where() +
                                                                           ": " + cec.message());
                                                      return;
                                                    }
                                                    self->connected(gen);
                                                  });
                            });
  }

  void connected(std::uint64_t gen) {
    connect_timer_.cancel();
    state_ = LinkState::kConnected;
    ++counters_.connects;
    if (ever_connected_) ++counters_.reconnects;
    ever_connected_ = true;
    backoff_ = opt_.backoff_initial;
    next_backoff_ = std::chrono::milliseconds{0};
    error_code ignored;
    socket_.set_option(tcp::no_delay(true), ignored);
    spdlog::info("COSMOS {}: connected", where());
    read_loop(gen);
  }

  void connect_failed(const std::string& reason) {
    ++counters_.connect_failures;
    drop(reason);
  }

  // An established connection failed.
  void lose(const std::string& reason) {
    if (state_ == LinkState::kConnected) ++counters_.connection_losses;
    drop(reason);
  }

  void close_all() {
    ++gen_;
    error_code ignored;
    socket_.close(ignored);
    resolver_.cancel();
    connect_timer_.cancel();
    backoff_timer_.cancel();
    exchange_timer_.cancel();
    buf_.consume(buf_.size());
    awaiting_ = false;
  }

  void drop(const std::string& reason) {
    last_error_ = reason;
    close_all();
    finish_op(reason);
    if (!running_) {
      state_ = LinkState::kDisconnected;
      return;
    }
    state_ = LinkState::kBackingOff;
    next_backoff_ = backoff_;
    spdlog::warn("COSMOS {}: {}; reconnecting in {} ms", where(), reason, backoff_.count());
    backoff_timer_.expires_after(backoff_);
    backoff_ = std::min(backoff_ * 2, opt_.backoff_max);
    auto self = shared_from_this();
    backoff_timer_.async_wait([self, gen = gen_](const error_code& ec) {
      if (ec || gen != self->gen_ || !self->running_) return;
      self->connect();
    });
  }

  // One read outstanding for the whole connection: a line that arrives with
  // no command outstanding is unsolicited, and an EOF is seen even when idle.
  void read_loop(std::uint64_t gen) {
    auto self = shared_from_this();
    asio::async_read_until(socket_, buf_, '\n', [self, gen](const error_code& ec, std::size_t n) {
      if (gen != self->gen_) return;
      if (ec == asio::error::not_found) {
        self->lose("COSMOS sent more than " + std::to_string(self->opt_.max_reply_bytes) +
                   " bytes without a newline: \"" +
                   cosmos::quote_reply(std::string(asio::buffers_begin(self->buf_.data()),
                                                   asio::buffers_end(self->buf_.data()))) +
                   "\"");
        return;
      }
      if (ec) {
        self->lose(ec == asio::error::eof ? "COSMOS closed the connection" : "reading from COSMOS: " + ec.message());
        return;
      }
      std::string line(asio::buffers_begin(self->buf_.data()),
                       asio::buffers_begin(self->buf_.data()) + static_cast<std::ptrdiff_t>(n));
      self->buf_.consume(n);
      line.pop_back();
      if (!line.empty() && line.back() == '\r') line.pop_back();
      if (!self->awaiting_) {
        self->lose("unsolicited line from COSMOS with no command outstanding: \"" + cosmos::quote_reply(line) + "\"");
        return;
      }
      self->on_reply(line);
      if (gen == self->gen_) self->read_loop(gen);
    });
  }

  void begin(Op op) {
    op_ = std::move(op);
    send_step();
  }

  void send_step() {
    const Step& step = op_->steps[op_->next];
    awaiting_ = true;
    const auto gen = gen_;
    const auto seq = ++exchange_seq_;
    auto self = shared_from_this();
    const std::string text = command_text(step.command);
    exchange_timer_.expires_after(opt_.exchange_timeout);
    exchange_timer_.async_wait([self, gen, seq, text](const error_code& ec) {
      if (ec || gen != self->gen_ || seq != self->exchange_seq_ || !self->awaiting_) return;
      ++self->counters_.timeouts;
      self->lose("no reply to '" + text + "' within " + std::to_string(self->opt_.exchange_timeout.count()) + " ms");
    });
    auto line = std::make_shared<std::string>(step.command.line);
    asio::async_write(socket_, asio::buffer(*line), [self, gen, line, text](const error_code& ec, std::size_t) {
      if (ec && gen == self->gen_) self->lose("sending '" + text + "' to COSMOS: " + ec.message());
    });
  }

  void on_reply(const std::string& line) {
    awaiting_ = false;
    exchange_timer_.cancel();
    ++counters_.exchanges;
    const Step& step = op_->steps[op_->next];
    try {
      if (step.weather) {
        op_->weather.weather = cosmos::parse_weather_reply(line);
      } else {
        const double v = cosmos::parse_set_reply(line, step.axis, step.command.value_mm, opt_.set_tolerance_mm);
        (step.axis == cosmos::Axis::kX ? op_->offsets.x_mm : op_->offsets.z_mm) = v;
      }
    } catch (const cosmos::ReplyError& e) {
      ++counters_.parse_errors;
      last_error_ = "reply to '" + command_text(step.command) + "': " + e.what();
      spdlog::warn("COSMOS {}: {}", where(), last_error_);
      finish_op(last_error_);
      return;
    }
    if (++op_->next < op_->steps.size()) {
      send_step();
    } else {
      finish_op("");
    }
  }

  // Completes the outstanding request (if any): its callback is posted.
  void finish_op(const std::string& error) {
    if (!op_) return;
    Op op = std::move(*op_);
    op_.reset();
    complete(std::move(op), error);
  }

  // Posts the request's callback with its result (error "" = success).
  void complete(Op op, const std::string& error) {
    if (op.weather_cb) {
      op.weather.error = error;
      if (!error.empty()) op.weather.weather.reset();
      asio::post(io_, [cb = std::move(op.weather_cb), r = std::move(op.weather)] { cb(r); });
    } else if (op.offsets_cb) {
      op.offsets.ok = error.empty();
      op.offsets.error = error;
      asio::post(io_, [cb = std::move(op.offsets_cb), r = std::move(op.offsets)] { cb(r); });
    }
  }

  asio::io_context& io_;
  ClientOptions opt_;
  tcp::socket socket_;
  tcp::resolver resolver_;
  asio::steady_timer connect_timer_, backoff_timer_, exchange_timer_;
  asio::streambuf buf_;
  bool running_ = false;
  bool ever_connected_ = false;
  bool awaiting_ = false;  // a command was sent and its reply line is due
  LinkState state_ = LinkState::kDisconnected;
  std::uint64_t gen_ = 0;           // connection generation: stale handlers compare and return
  std::uint64_t exchange_seq_ = 0;  // exchange number: a stale timeout compares and returns
  std::chrono::milliseconds backoff_, next_backoff_{0};
  std::optional<Op> op_;
  std::string last_error_;
  ClientCounters counters_;
};

CosmosClient::CosmosClient(boost::asio::io_context& io, ClientOptions options)
    : impl_(std::make_shared<Impl>(io, std::move(options))) {}
CosmosClient::~CosmosClient() { impl_->stop(); }
void CosmosClient::start() { impl_->start(); }
void CosmosClient::stop() { impl_->stop(); }
bool CosmosClient::idle() const noexcept { return impl_->idle(); }
void CosmosClient::send_offsets(std::optional<double> x_mm, std::optional<double> z_mm, OffsetsCallback callback) {
  impl_->send_offsets(x_mm, z_mm, std::move(callback));
}
void CosmosClient::poll_weather(WeatherCallback callback) { impl_->poll_weather(std::move(callback)); }
LinkStatus CosmosClient::status() const { return impl_->status(); }
const ClientOptions& CosmosClient::options() const noexcept { return impl_->options(); }

}  // namespace mao::cosmos_net
