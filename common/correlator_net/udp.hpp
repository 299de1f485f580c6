#pragma once
// UDP transport for the correlator's VDIF datagrams (Boost.Asio), on an
// io_context the caller owns and runs; every handler runs on that context's
// thread(s).
//
// - DatagramListener: binds address:port (port 0 = ephemeral, see
//   local_endpoint()), optionally joins a multicast group on an interface,
//   and hands each datagram to a handler. One receive buffer of 64 KiB is
//   allocated at construction and reused (a datagram larger than 1312 bytes
//   arrives whole, so the assembler can count it as oversized).
// - VdifReceiver: a DatagramListener feeding a correlator::SpectrumAssembler;
//   complete spectra go to the caller's handler (the view is valid during the
//   call only). mao's code allocates nothing per datagram; Asio recycles the
//   memory of its receive handler (not checked by a test).
// - DatagramSender: send_to one destination. It refuses non-loopback and
//   multicast destinations unless allow_remote is set, so a test or a tool
//   run by mistake cannot spray a real network.
// - CorrelatorEplPipeline: VdifReceiver + correlator::EplEstimator, a
//   handler per EPL period (complete spectra only; the sensor bridge's
//   correlator source adds the time gate, partial spectra and the stream's
//   end on a DatagramListener itself).
//
// Construction failures (bad address, port in use, join failure) throw
// std::runtime_error with the address and the system's message.

#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/udp.hpp>
#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "correlator/epl_estimator.hpp"
#include "correlator/spectrum_assembler.hpp"

namespace mao::correlator_net {

struct ListenConfig {
  std::string address = "127.0.0.1";  // local address to bind (0.0.0.0 for a multicast group on any)
  std::uint16_t port = 0;             // 0: ephemeral
  std::optional<std::string> group = std::nullopt;  // multicast group to join, e.g. 239.0.0.1
  std::string interface_address = "0.0.0.0";  // interface for the join
  int receive_buffer_bytes = 4 << 20;  // SO_RCVBUF request (the kernel may cap it)
};

// "host:port" -> (host, port); throws std::invalid_argument naming the text.
std::pair<std::string, std::uint16_t> parse_host_port(const std::string& text);

class DatagramListener {
 public:
  using Handler = std::function<void(const std::uint8_t* data, std::size_t size)>;
  DatagramListener(boost::asio::io_context& io, const ListenConfig& config, Handler handler);
  DatagramListener(const DatagramListener&) = delete;
  DatagramListener& operator=(const DatagramListener&) = delete;
  ~DatagramListener();

  void start();  // begins receiving (idempotent)
  void stop();   // cancels and closes the socket
  boost::asio::ip::udp::endpoint local_endpoint() const;
  std::uint64_t receive_errors() const noexcept { return receive_errors_; }

 private:
  void receive();

  boost::asio::ip::udp::socket socket_;
  boost::asio::ip::udp::endpoint sender_;
  std::vector<std::uint8_t> buffer_;
  Handler handler_;
  bool receiving_ = false;
  std::uint64_t receive_errors_ = 0;
};

struct ReceiverConfig {
  ListenConfig listen;
  correlator::AssemblerConfig assembler;
};

class VdifReceiver {
 public:
  using SpectrumHandler = std::function<void(const correlator::SpectrumView&)>;
  VdifReceiver(boost::asio::io_context& io, const ReceiverConfig& config, SpectrumHandler on_spectrum);

  void start() { listener_.start(); }
  void stop() { listener_.stop(); }
  boost::asio::ip::udp::endpoint local_endpoint() const { return listener_.local_endpoint(); }
  const correlator::AssemblerCounters& counters() const noexcept { return assembler_.counters(); }
  std::uint64_t receive_errors() const noexcept { return listener_.receive_errors(); }
  correlator::SpectrumAssembler& assembler() noexcept { return assembler_; }

 private:
  correlator::SpectrumAssembler assembler_;
  SpectrumHandler on_spectrum_;
  DatagramListener listener_;
};

// The correlator side of the EPL sensor bridge in one object: VDIF datagrams
// -> assembler -> EPL estimator; on_period gets each finished EPL period (the
// reference is valid during the call). For the bridge's EplReading, feed i:
// epl(i) = period.feeds[i].epl_m, valid(i) = period.feeds[i].valid,
// quality(i) = period.feeds[i].residual_m (metres; feeds in
// EplEstimatorConfig::feed_names order = the profile's radiator names).
// Status for logging: counters() (datagram outcomes) and each FeedEpl's status.
class CorrelatorEplPipeline {
 public:
  using PeriodHandler = std::function<void(const correlator::EplPeriod&)>;
  CorrelatorEplPipeline(boost::asio::io_context& io, const ReceiverConfig& receiver,
                        correlator::EplEstimatorConfig estimator, PeriodHandler on_period)
      : estimator_(std::move(estimator)),
        on_period_(std::move(on_period)),
        receiver_(io, receiver, [this](const correlator::SpectrumView& s) {
          if (estimator_.add(s) && on_period_) on_period_(estimator_.result());
        }) {}

  void start() { receiver_.start(); }
  void stop() { receiver_.stop(); }
  // Ends the period being accumulated now (e.g. the stream stopped); calls on_period if it had data.
  void flush() {
    if (estimator_.flush() && on_period_) on_period_(estimator_.result());
  }
  boost::asio::ip::udp::endpoint local_endpoint() const { return receiver_.local_endpoint(); }
  const correlator::AssemblerCounters& counters() const noexcept { return receiver_.counters(); }
  const correlator::EplEstimator& estimator() const noexcept { return estimator_; }

 private:
  correlator::EplEstimator estimator_;
  PeriodHandler on_period_;
  VdifReceiver receiver_;
};

class DatagramSender {
 public:
  DatagramSender(boost::asio::io_context& io, const std::string& address, std::uint16_t port, bool allow_remote = false);
  // Blocking send; false (and error() set) on failure.
  bool send(const std::uint8_t* data, std::size_t size);
  const std::string& error() const noexcept { return error_; }
  std::uint64_t sent() const noexcept { return sent_; }

 private:
  boost::asio::ip::udp::socket socket_;
  boost::asio::ip::udp::endpoint destination_;
  std::string error_;
  std::uint64_t sent_ = 0;
};

}  // namespace mao::correlator_net
