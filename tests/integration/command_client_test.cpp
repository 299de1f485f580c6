// The command client (service/command_client.hpp) against the real command
// server: a ServiceShell in this process, on loopback DDS, one domain per
// test (180-183) so that tests run in parallel do not see each other's shell.
// What the client returns is checked against what the shell is specified to
// answer (service_shell.hpp): ACCEPTED "received" at once; ENABLE while the
// shell listens for another instance is COMPLETED only when the listening
// ends; a kind the shell does not handle is REJECTED naming why.

#include <gtest/gtest.h>

#include <boost/asio/io_context.hpp>
#include <chrono>
#include <string>
#include <thread>

#include "service/command_client.hpp"
#include "service/service_shell.hpp"
#include <spdlog/spdlog.h>

namespace {

using namespace std::chrono_literals;
using mao::service::CommandRequest;
using mao::service::Connection;
using mao::service::SendOutcome;

constexpr const char* kTelescope = "client-test";

std::string text(const char* field, std::size_t n) { return std::string(field, strnlen(field, n)); }

// A real service shell ("controller") running on its own thread.
class Server {
 public:
  Server(int domain, double heartbeat_s) {
    mao::service::ShellOptions o;
    o.service = "controller";
    o.telescope_id = kTelescope;
    o.domain_id = domain;
    o.heartbeat_s = heartbeat_s;
    o.log_level = "warn";
    shell_ = std::make_unique<mao::service::ServiceShell>(io_, o);
    thread_ = std::thread([this] { exit_code_ = shell_->run(); });
  }
  // Stops the shell; its lifecycle state just before (stopping is SHUTDOWN).
  mao::service::State stop() {
    if (thread_.joinable()) {
      boost::asio::post(io_, shell_->guarded([this] {
        state_ = shell_->lifecycle().state();
        shell_->stop();
      }));
      thread_.join();
    }
    return state_;
  }
  void release() {
    stop();
    shell_.reset();
    spdlog::drop("mao-controller");  // the shell's named logger, so the next test's shell can register it
  }
  ~Server() { release(); }
  mao::service::ServiceShell& shell() { return *shell_; }

 private:
  boost::asio::io_context io_;
  std::unique_ptr<mao::service::ServiceShell> shell_;
  std::thread thread_;
  int exit_code_ = 0;
  mao::service::State state_ = mao::service::State::kStandby;
};

CommandRequest request(mao_msg_OperatorCommandKind kind, std::chrono::milliseconds timeout) {
  CommandRequest r;
  r.service = "controller";
  r.kind = kind;
  r.timeout = timeout;
  r.issuer = "client-test";
  return r;
}

TEST(CommandClient, EnableIsAcceptedThenCompletedWhenTheShellIsDoneListening) {
  Server server(180, 0.1);  // listens max(2 x 0.1 s, 0.5 s) = 0.5 s
  const auto sut = mao::service::send_command(Connection{180, kTelescope}, request(mao_msg_CMD_ENABLE, 5s));

  EXPECT_EQ(sut.outcome, SendOutcome::kCompleted) << sut.reason;
  EXPECT_TRUE(sut.sent);
  EXPECT_NE(sut.command_id, 0u);
  ASSERT_EQ(sut.acks.size(), 2u);
  EXPECT_EQ(sut.acks[0].result, mao_msg_ACK_ACCEPTED);
  EXPECT_EQ(text(sut.acks[0].reason, sizeof sut.acks[0].reason), "received");
  EXPECT_EQ(sut.acks[1].result, mao_msg_ACK_COMPLETED);
  EXPECT_EQ(sut.acks[1].command_id, sut.command_id);
  EXPECT_EQ(text(sut.acks[1].service, sizeof sut.acks[1].service), "controller");
  // Re-sent copies (every 200 ms while the shell listens) are answered again
  // by the shell and counted once; the command did what it says.
  EXPECT_EQ(server.stop(), mao::service::State::kEnabled);
}

TEST(CommandClient, AKindTheShellDoesNotHandleIsRejectedNamingWhy) {
  Server server(181, 0.1);
  auto r = request(mao_msg_CMD_RESET, 5s);  // a controller's kind: a bare shell has no handler for it
  const auto sut = mao::service::send_command(Connection{181, kTelescope}, r);

  EXPECT_EQ(sut.outcome, SendOutcome::kRejected);
  EXPECT_EQ(sut.reason, "not a command for the controller");
  ASSERT_FALSE(sut.acks.empty());
  EXPECT_EQ(sut.acks.back().result, mao_msg_ACK_REJECTED);
}

TEST(CommandClient, NoCompletedWithinTheTimeoutIsATimeoutAfterSending) {
  Server server(182, 2.0);  // listens 2 x 2 s = 4 s: ENABLE is ACCEPTED, not COMPLETED, within 1 s
  const auto sut = mao::service::send_command(Connection{182, kTelescope}, request(mao_msg_CMD_ENABLE, 1s));

  EXPECT_EQ(sut.outcome, SendOutcome::kTimeout);
  EXPECT_TRUE(sut.sent);
  ASSERT_EQ(sut.acks.size(), 1u);
  EXPECT_EQ(sut.acks[0].result, mao_msg_ACK_ACCEPTED);
  EXPECT_EQ(sut.reason, "no COMPLETED from controller");
}

TEST(CommandClient, NoSuchServiceTimesOutUnsentNamingTheMissingReader) {
  Server server(183, 0.1);  // a controller is there; the command is for the homology
  auto r = request(mao_msg_CMD_ENABLE, 500ms);
  r.service = "homology";
  const auto sut = mao::service::send_command(Connection{183, kTelescope}, r);

  EXPECT_EQ(sut.outcome, SendOutcome::kTimeout);
  EXPECT_FALSE(sut.sent);
  EXPECT_TRUE(sut.acks.empty());
  EXPECT_EQ(sut.reason, "no mao_operator_command reader of homology matched");
}

}  // namespace
