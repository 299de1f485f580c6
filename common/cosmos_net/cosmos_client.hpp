#pragma once
// CosmosClient: mao's TCP link to COSMOS (the 45 m antenna control system),
// on a caller-supplied boost::asio::io_context, used from that context's one
// thread only.
//
// - start() connects (resolve + connect bounded by connect_timeout) and keeps
//   the link up: after a failure or a lost connection it waits a backoff that
//   starts at backoff_initial and doubles up to backoff_max, then retries;
//   a successful connection resets the backoff.
// - Strictly one exchange in flight: one command line sent, one reply line
//   (up to '\n', a trailing '\r' dropped, at most max_reply_bytes) read, all
//   within exchange_timeout. A request made while busy or not connected is
//   refused at once (its callback gets the reason); nothing is queued.
// - A timeout drops the connection (then backoff and reconnect), so a late
//   reply can never be read as the answer to a later command. Bytes that
//   arrive when no command is outstanding are unsolicited: the connection is
//   dropped as well rather than guess which command they belong to.
// - A reply that does not parse fails the request with the quoted reply
//   (cosmos::ReplyError text) and counts a parse error; the connection stays,
//   since the reply line was read whole.
// - Offsets beyond the COSMOS hard limits, NaN or inf are refused before
//   anything is sent (cosmos::make_pushsub). Step limits are the caller's
//   (cosmos::OffsetLimiter; CosmosDrive applies them).
// Callbacks are always posted to the io_context, never called inside the
// request, and are called exactly once (with "stopped" after stop()).

#include <boost/asio/io_context.hpp>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "cosmos/protocol.hpp"

namespace mao::cosmos_net {

enum class LinkState { kDisconnected, kConnecting, kConnected, kBackingOff };
const char* to_string(LinkState state) noexcept;  // "disconnected", "connecting", "connected", "backing-off"

struct ClientOptions {
  std::string host = "127.0.0.1";
  std::uint16_t port = 11111;
  std::chrono::milliseconds connect_timeout{2000};
  std::chrono::milliseconds exchange_timeout{1000};
  std::chrono::milliseconds backoff_initial{250};
  std::chrono::milliseconds backoff_max{8000};
  double set_tolerance_mm = cosmos::kDefaultSetTolerance_mm;  // |confirmed - sent| allowed in "set" replies
  std::size_t max_reply_bytes = 4096;
};

struct ClientCounters {
  std::uint64_t exchanges = 0;         // reply lines received (parsed or not)
  std::uint64_t timeouts = 0;          // exchanges without a reply in time
  std::uint64_t parse_errors = 0;      // reply lines that did not parse
  std::uint64_t connects = 0;          // connections established
  std::uint64_t reconnects = 0;        // of which after the first
  std::uint64_t connect_failures = 0;  // attempts that failed or timed out
  std::uint64_t connection_losses = 0; // established connections dropped (by COSMOS, timeout, error)
  std::uint64_t refused = 0;           // requests refused: busy, not connected, stopped, bad value
};

struct LinkStatus {
  LinkState state = LinkState::kDisconnected;
  std::string last_error;  // "" until the first error; kept after recovery
  ClientCounters counters;
  std::chrono::milliseconds next_backoff{0};  // the wait before the next reconnect attempt
};

struct OffsetsResult {
  bool ok = false;
  std::string error;              // "" when ok
  std::optional<double> x_mm;     // what COSMOS confirmed with "set x", if that exchange succeeded
  std::optional<double> z_mm;     // what COSMOS confirmed with "set z"
};
struct WeatherResult {
  std::optional<cosmos::Weather> weather;  // set when ok
  std::string error;
};
using OffsetsCallback = std::function<void(const OffsetsResult&)>;
using WeatherCallback = std::function<void(const WeatherResult&)>;

class CosmosClient {
 public:
  // Throws std::invalid_argument for an empty host, port 0, non-positive
  // timeouts or backoffs, backoff_max < backoff_initial, a negative or
  // non-finite tolerance, or max_reply_bytes < 64.
  CosmosClient(boost::asio::io_context& io, ClientOptions options);
  ~CosmosClient();  // stop()
  CosmosClient(const CosmosClient&) = delete;
  CosmosClient& operator=(const CosmosClient&) = delete;

  void start();  // connect and keep the link up (idempotent)
  void stop();   // close now, no more reconnects; an outstanding request gets "stopped"

  // True when connected and no exchange is in flight: a request now will be sent.
  bool idle() const noexcept;

  // pushsub x (if given), then pushsub z (if given); each reply checked
  // against what was sent. A failure of the x exchange skips z.
  void send_offsets(std::optional<double> x_mm, std::optional<double> z_mm, OffsetsCallback callback);
  // pullwte.
  void poll_weather(WeatherCallback callback);

  LinkStatus status() const;
  const ClientOptions& options() const noexcept;

  class Impl;

 private:
  std::shared_ptr<Impl> impl_;
};

}  // namespace mao::cosmos_net
