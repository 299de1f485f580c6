#pragma once
// The DDS side of a tool that observes mao's topics (mao-monitor,
// mao-record): one io_context, the participant in the telescope's
// partition, and the readers (ObserverReader, status_partition.hpp), run
// until a duration ends, SIGINT / SIGTERM (when asked) or stop(). Every
// reader's handler is posted into the io_context and runs on run()'s thread
// (a tool's Context, endpoints.hpp): no lock.
//
// Included by the observing tools only.

#include <boost/asio/io_context.hpp>
#include <boost/asio/signal_set.hpp>
#include <boost/asio/steady_timer.hpp>

#include <chrono>
#include <csignal>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <ostream>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "cli/seconds.hpp"
#include "dds_layer/endpoints.hpp"
#include "dds_layer/entity.hpp"
#include "dds_layer/status_partition.hpp"

namespace mao::dds_layer {

class Observer {
 public:
  // Joins `domain_id` (already configured) in `telescope_id`'s partition.
  // `program` ("mao-monitor") starts the warnings written to `log`.
  // `reader_depth`: every reader keeps this many samples per instance, so
  // that a burst between two takes is kept, not overwritten (history is not
  // a requested / offered policy: any depth matches any writer). Throws
  // DdsError.
  Observer(dds_domainid_t domain_id, const std::string& telescope_id, std::string program, std::ostream& log,
           int reader_depth)
      : participant_(domain_id, telescope_id),
        end_timer_(io_),
        signals_(io_),
        program_(std::move(program)),
        log_(log),
        reader_depth_(reader_depth) {}
  // The readers (and their handlers) go first, before the io_context.
  ~Observer() { close_readers(); }
  Observer(const Observer&) = delete;
  Observer& operator=(const Observer&) = delete;

  boost::asio::io_context& io() noexcept { return io_; }

  // Reads T's topic with `qos` (its history set to the reader depth) into
  // `on`. On mao_status, a sample refused by the status partition's rules
  // is warned about on the log: the first, then every 100th.
  template <class T>
  void observe(ReaderOn<T> on, QosPtr qos) {
    dds_qset_history(qos.get(), DDS_HISTORY_KEEP_LAST, reader_depth_);
    auto reader = std::make_shared<ObserverReader<T>>(Context(participant_, io_), std::move(on), std::move(qos));
    if constexpr (std::is_same_v<T, mao_msg_ComponentStatus>) {
      reader->on_refused([this](const std::string& what, std::uint64_t refusals) {
        if (refusals == 1 || refusals % 100 == 0) {
          log_ << program_ << ": warning: " << what << " (" << refusals << " refused so far)" << std::endl;
        }
      });
    }
    takers_.push_back([r = reader.get()] { r->take(); });
    readers_.push_back(std::move(reader));
  }

  // Runs the io_context on this thread until stop(); after `duration_s`
  // (given) it calls `at_end` (if any) and stops; with `handle_signals`
  // SIGINT / SIGTERM stop it too.
  void run(std::optional<double> duration_s, bool handle_signals, std::function<void()> at_end = {}) {
    if (duration_s) {
      end_timer_.expires_after(cli::to_duration<std::chrono::steady_clock::duration>(*duration_s, "--duration"));
      end_timer_.async_wait([this, at_end = std::move(at_end)](const boost::system::error_code& ec) {
        if (ec) return;
        if (at_end) at_end();
        io_.stop();
      });
    }
    if (handle_signals) {
      signals_.add(SIGINT);
      signals_.add(SIGTERM);
      signals_.async_wait([this](const boost::system::error_code& ec, int) {
        if (!ec) io_.stop();
      });
    }
    io_.run();
  }
  // Safe from any thread.
  void stop() { io_.stop(); }

  // Takes what every reader still holds, into its handler (after run(): what
  // arrived after the loop stopped).
  void take_all() {
    for (auto& take : takers_) take();
  }
  // Deletes the readers: no handler runs after this.
  void close_readers() {
    takers_.clear();
    readers_.clear();
  }

 private:
  boost::asio::io_context io_;
  Participant participant_;
  std::vector<std::shared_ptr<void>> readers_;  // ObserverReader<T>, type-erased
  std::vector<std::function<void()>> takers_;   // take() of each
  boost::asio::steady_timer end_timer_;
  boost::asio::signal_set signals_;
  std::string program_;
  std::ostream& log_;
  int reader_depth_;
};

}  // namespace mao::dds_layer
