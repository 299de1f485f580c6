#include "correlator_net/udp.hpp"

#include <boost/asio/ip/address.hpp>
#include <boost/asio/ip/multicast.hpp>
#include <stdexcept>

namespace mao::correlator_net {

namespace asio = boost::asio;
using asio::ip::udp;

namespace {

asio::ip::address address_of(const std::string& text, const char* what) {
  boost::system::error_code ec;
  const auto a = asio::ip::make_address(text, ec);
  if (ec) throw std::invalid_argument(std::string(what) + " '" + text + "' is not an IP address");
  return a;
}

}  // namespace

std::pair<std::string, std::uint16_t> parse_host_port(const std::string& text) {
  const auto colon = text.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == text.size()) {
    throw std::invalid_argument("'" + text + "' is not ADDRESS:PORT");
  }
  const std::string host = text.substr(0, colon);
  const std::string port_text = text.substr(colon + 1);
  unsigned long port = 0;
  std::size_t used = 0;
  try {
    port = std::stoul(port_text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != port_text.size() || port > 65535) {
    throw std::invalid_argument("port '" + port_text + "' in '" + text + "' is not a number 0..65535");
  }
  address_of(host, "address");
  return {host, static_cast<std::uint16_t>(port)};
}

DatagramListener::DatagramListener(asio::io_context& io, const ListenConfig& config, Handler handler)
    : socket_(io), buffer_(65536), handler_(std::move(handler)) {
  const auto bind_address = address_of(config.address, "listen address");
  const udp::endpoint local(bind_address, config.port);
  boost::system::error_code ec;
  socket_.open(local.protocol(), ec);
  if (!ec && config.group) socket_.set_option(asio::socket_base::reuse_address(true), ec);
  if (!ec) {
    boost::system::error_code ignored;  // the kernel caps the size; a smaller buffer is not an error
    socket_.set_option(asio::socket_base::receive_buffer_size(config.receive_buffer_bytes), ignored);
    socket_.bind(local, ec);
  }
  if (ec) {
    throw std::runtime_error("cannot bind UDP " + config.address + ":" + std::to_string(config.port) + ": " + ec.message());
  }
  if (config.group) {
    const auto group = address_of(*config.group, "multicast group");
    if (!group.is_multicast()) throw std::invalid_argument("'" + *config.group + "' is not a multicast group");
    const auto iface = address_of(config.interface_address, "interface address");
    if (group.is_v4()) {
      socket_.set_option(asio::ip::multicast::join_group(group.to_v4(), iface.to_v4()), ec);
    } else {
      socket_.set_option(asio::ip::multicast::join_group(group), ec);
    }
    if (ec) {
      throw std::runtime_error("cannot join multicast group " + *config.group + " on " + config.interface_address +
                               ": " + ec.message());
    }
  }
}

DatagramListener::~DatagramListener() {
  boost::system::error_code ignored;
  socket_.close(ignored);
}

void DatagramListener::start() {
  if (receiving_ || !socket_.is_open()) return;
  receiving_ = true;
  receive();
}

void DatagramListener::stop() {
  receiving_ = false;
  boost::system::error_code ignored;
  socket_.cancel(ignored);
  socket_.close(ignored);
}

udp::endpoint DatagramListener::local_endpoint() const { return socket_.local_endpoint(); }

void DatagramListener::receive() {
  socket_.async_receive_from(asio::buffer(buffer_), sender_, [this](const boost::system::error_code& ec, std::size_t n) {
    if (ec == asio::error::operation_aborted || !receiving_) return;
    if (ec) {
      ++receive_errors_;
    } else {
      handler_(buffer_.data(), n);
    }
    receive();
  });
}

VdifReceiver::VdifReceiver(asio::io_context& io, const ReceiverConfig& config, SpectrumHandler on_spectrum)
    : assembler_(config.assembler),
      on_spectrum_(std::move(on_spectrum)),
      listener_(io, config.listen, [this](const std::uint8_t* data, std::size_t size) {
        const correlator::PushResult r = assembler_.push(data, size);
        if (r.spectrum && on_spectrum_) on_spectrum_(*r.spectrum);
      }) {}

DatagramSender::DatagramSender(asio::io_context& io, const std::string& address, std::uint16_t port, bool allow_remote)
    : socket_(io) {
  const auto a = address_of(address, "destination");
  if (!allow_remote && (!a.is_loopback() || a.is_multicast())) {
    throw std::invalid_argument("destination " + address +
                                " is not a loopback address (sending elsewhere needs allow_remote / --allow-remote)");
  }
  if (port == 0) throw std::invalid_argument("destination port must be 1..65535, got 0");
  destination_ = udp::endpoint(a, port);
  boost::system::error_code ec;
  socket_.open(destination_.protocol(), ec);
  if (!ec && a.is_multicast()) socket_.set_option(asio::ip::multicast::hops(1), ec);  // TTL 1, as the correlator
  if (!ec) socket_.set_option(asio::socket_base::send_buffer_size(4 << 20), ec);
  if (ec) throw std::runtime_error("cannot open UDP socket to " + address + ": " + ec.message());
}

bool DatagramSender::send(const std::uint8_t* data, std::size_t size) {
  boost::system::error_code ec;
  socket_.send_to(asio::buffer(data, size), destination_, 0, ec);
  if (ec) {
    error_ = ec.message();
    return false;
  }
  ++sent_;
  return true;
}

}  // namespace mao::correlator_net
