// mao_dispatch_bench: what a sample costs under each of the two threading
// models a service could have (README, "Threading"), measured as a round trip
// between two processes (two DDS hops, like ddsperf ping / pong and like the
// loop's bridge -> controller -> actuator):
//   deliver: the handler runs on the Cyclone thread that delivered the sample,
//            under a plain std::mutex that the io thread's timers also take;
//   post:    the listener only posts the handler into a Boost.Asio io_context,
//            whose one thread runs every handler and timer (no lock);
//   defer:   deliver, with mao's rule that locks never nest (events.hpp): a
//            write made under the lock is made when it is released
//            (dds_layer::detail::HeldLock, write_or_defer).
// Both sides (ping and pong) use the same model. The ping side sends from an
// io_context timer at --rate, as the services' timers do; each reply carries
// the ping's send time, so the round trip is measured on one clock.
//   mao_dispatch_bench --mode deliver|post|defer [--rate HZ] [--seconds S] [--domain D]
// (it starts its own pong: the same binary with --pong). Prints p50 / p90 /
// p99 / p99.9 in microseconds. Uses CYCLONEDDS_URI, else the embedded
// loopback-only configuration (dds_layer::configure_domain).
#include <CLI/CLI.hpp>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <boost/asio/io_context.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/steady_timer.hpp>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "dds_layer/domain.hpp"
#include "dds_layer/entity.hpp"
#include "dds_layer/events.hpp"
#include "dds_layer/qos.hpp"
#include "mao.h"

namespace {

using mao::dds_layer::Participant;

std::int64_t mono_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

// One side: a reader of `in`, a writer of `out`, handling in `mode`.
class Side {
 public:
  Side(Participant& p, boost::asio::io_context& io, bool post, bool defer, const char* in, const char* out,
       std::function<void(const mao_msg_EplMeasurement&)> handle)
      : io_(io),
        post_(post),
        defer_(defer),
        handle_(std::move(handle)),
        qos_(mao::dds_layer::make_qos(mao::dds_layer::QosProfile::kSensorStream)),
        in_topic_(p, mao_msg_EplMeasurement_desc, in),
        out_topic_(p, mao_msg_EplMeasurement_desc, out),
        listener_(dds_create_listener(this)),
        writer_(mao::dds_layer::check(dds_create_writer(p.publisher(), out_topic_.get(), qos_.get(), nullptr), "writer")) {
    dds_lset_data_available(listener_, &Side::on_data);
    reader_ = mao::dds_layer::Entity(
        mao::dds_layer::check(dds_create_reader(p.subscriber(), in_topic_.get(), qos_.get(), listener_), "reader"));
  }
  ~Side() {
    reader_.reset();
    dds_delete_listener(listener_);
  }
  void write(const mao_msg_EplMeasurement& s) {
    if (defer_) {
      mao::dds_layer::detail::write_or_defer(writer_.get(), &s, sizeof s);
    } else {
      dds_write(writer_.get(), &s);
    }
  }
  std::mutex& mutex() { return outbox_.mutex; }
  mao::dds_layer::detail::Outbox& outbox() { return outbox_; }

 private:
  static void on_data(dds_entity_t, void* self) {
    auto* s = static_cast<Side*>(self);
    if (s->post_) {
      boost::asio::post(s->io_, [s] { s->take(); });
    } else if (s->defer_) {
      mao::dds_layer::detail::HeldLock lock(s->outbox_);
      s->take();
    } else {
      std::scoped_lock lock(s->outbox_.mutex);
      s->take();
    }
  }
  void take() {
    mao_msg_EplMeasurement sample{};
    void* p = &sample;
    dds_sample_info_t info{};
    while (dds_take(reader_.get(), &p, &info, 1, 1) == 1) {
      if (info.valid_data) handle_(sample);
    }
  }

  boost::asio::io_context& io_;
  bool post_;
  bool defer_;
  std::function<void(const mao_msg_EplMeasurement&)> handle_;
  mao::dds_layer::QosPtr qos_;
  mao::dds_layer::Topic in_topic_, out_topic_;
  dds_listener_t* listener_;
  mao::dds_layer::Entity writer_;
  mao::dds_layer::Entity reader_;
  mao::dds_layer::detail::Outbox outbox_;  // its mutex is the service lock
};

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())))];
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"mao_dispatch_bench: round trip under the deliver / post threading models"};
  std::string mode = "deliver";
  double rate = 1000.0, seconds = 10.0;
  int domain = 170;
  bool pong = false;
  app.add_option("--mode", mode)->check(CLI::IsMember({"deliver", "post", "defer"}));
  app.add_option("--rate", rate)->check(CLI::Range(1.0, 10000.0));
  app.add_option("--seconds", seconds)->check(CLI::Range(0.5, 3600.0));
  app.add_option("--domain", domain)->check(CLI::Range(0, 230));
  app.add_flag("--pong", pong);
  CLI11_PARSE(app, argc, argv);
  const bool post = mode == "post";
  const bool defer = mode == "defer";
  mao::dds_layer::configure_domain(static_cast<dds_domainid_t>(domain), "");
  Participant participant(static_cast<dds_domainid_t>(domain), "bench");
  boost::asio::io_context io;
  auto work = boost::asio::make_work_guard(io);

  if (pong) {
    Side* self = nullptr;
    Side side(participant, io, post, defer, "mao_bench_ping", "mao_bench_pong",
              [&self](const mao_msg_EplMeasurement& s) { self->write(s); });
    self = &side;
    boost::asio::steady_timer stop(
        io, std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(seconds + 3.0)));
    stop.async_wait([&](auto) { io.stop(); });
    io.run();
    return 0;
  }

  // The pong: this binary again.
  std::vector<std::string> args = {"/proc/self/exe", "--pong", "--mode", mode, "--domain", std::to_string(domain),
                                   "--seconds", std::to_string(seconds)};
  std::vector<char*> argp;
  for (auto& a : args) argp.push_back(a.data());
  argp.push_back(nullptr);
  pid_t child = 0;
  if (posix_spawn(&child, "/proc/self/exe", nullptr, nullptr, argp.data(), environ) != 0) {
    std::perror("posix_spawn");
    return 1;
  }
  std::vector<double> rtt_us;
  rtt_us.reserve(static_cast<std::size_t>(rate * seconds) + 16);
  const std::int64_t warmup_end = mono_ns() + 1'500'000'000;  // discovery and first samples
  Side side(participant, io, post, defer, "mao_bench_pong", "mao_bench_ping", [&](const mao_msg_EplMeasurement& s) {
    const std::int64_t now = mono_ns();
    if (s.source_time_ns >= warmup_end) rtt_us.push_back(static_cast<double>(now - s.source_time_ns) * 1e-3);
  });
  boost::asio::steady_timer timer(io);
  const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(1.0 / rate));
  const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(1500) +
                   std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(seconds));
  auto next = std::chrono::steady_clock::now();
  std::uint64_t sequence = 0;
  std::function<void()> tick = [&] {
    if (std::chrono::steady_clock::now() > end) {
      io.stop();
      return;
    }
    {
      std::unique_lock<std::mutex> lock(side.mutex(), std::defer_lock);
      std::optional<mao::dds_layer::detail::HeldLock> held;
      if (defer) {
        held.emplace(side.outbox());  // the write below is made when this block ends
      } else if (!post) {
        lock.lock();  // a service's timer takes the service lock in the deliver model
      }
      mao_msg_EplMeasurement s{};
      s.sequence_number = ++sequence;
      s.radiator_count = 5;
      s.source_time_ns = mono_ns();
      side.write(s);
    }
    next += period;
    timer.expires_at(next);
    timer.async_wait([&](const boost::system::error_code& ec) {
      if (!ec) tick();
    });
  };
  tick();
  io.run();
  int status = 0;
  waitpid(child, &status, 0);
  const double sent = static_cast<double>(sequence);
  std::printf("mode %s, %.0f Hz, %.1f s: %zu round trips (of %.0f sent, incl. warm-up); us p50 %.1f p90 %.1f p99 %.1f "
              "p99.9 %.1f max %.1f\n",
              mode.c_str(), rate, seconds, rtt_us.size(), sent, percentile(rtt_us, 0.5), percentile(rtt_us, 0.9),
              percentile(rtt_us, 0.99), percentile(rtt_us, 0.999), percentile(rtt_us, 1.0));
  return rtt_us.empty() ? 1 : 0;
}
