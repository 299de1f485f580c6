// service/roster.hpp (pure): the shell's detail keys, the LOST rule and the
// one-live-instance rule's seniority, with instants chosen by hand.

#include <gtest/gtest.h>

#include <string>

#include "service/roster.hpp"

namespace {

using mao::service::Instance;
using mao::service::Roster;

constexpr std::int64_t kS = 1'000'000'000;  // ns per s

Instance instance(const char* component, std::uint64_t incarnation, std::int64_t heard_ns, double heartbeat_s = 0.2,
                  std::int64_t started_ns = 100) {
  Instance i;
  i.service = component;
  i.incarnation = incarnation;
  i.host = "obs1";
  i.pid = 10 + static_cast<std::int64_t>(incarnation);
  i.started_ns = started_ns;
  i.heartbeat_s = heartbeat_s;
  i.heard_ns = heard_ns;
  return i;
}

TEST(ShellKeys, ParsedFromTheEndOfTheDetailSoTheServicesTextCannotStandInForThem) {
  // The service's part quotes a reply that contains the same keys: the
  // shell's own (the last heartbeat_s=) win.
  const auto keys = mao::service::parse_shell_keys(
      "cosmos=connected last_error=\"heartbeat_s=99 started_ns=1\" holding=0 heartbeat_s=0.25 "
      "started_ns=1765000000000000000 lost=controller@obs2:77,sensor-bridge@obs1:5 other_instance=obs3:9:00ab");
  EXPECT_EQ(keys.heartbeat_s, 0.25);
  EXPECT_EQ(keys.started_ns, 1765000000000000000);
  EXPECT_EQ(keys.lost, "controller@obs2:77,sensor-bridge@obs1:5");
  EXPECT_EQ(keys.other_instance, "obs3:9:00ab");
  // Without them (an older writer) or malformed: the defaults.
  const auto none = mao::service::parse_shell_keys("mode=closed-loop");
  EXPECT_EQ(none.heartbeat_s, mao::service::kDefaultHeartbeatS);
  EXPECT_EQ(none.started_ns, 0);
  const auto bad = mao::service::parse_shell_keys("heartbeat_s=-1 started_ns=x");
  EXPECT_EQ(bad.heartbeat_s, mao::service::kDefaultHeartbeatS);
  EXPECT_EQ(bad.started_ns, 0);
}

TEST(ShellKeys, JoiningCutsTheServicesPartNeverTheShellsKeys) {
  mao::service::ShellKeys keys;
  keys.heartbeat_s = 0.5;
  keys.started_ns = 42;
  const std::string shell = mao::service::format_shell_keys(keys);
  EXPECT_EQ(shell, "heartbeat_s=0.5 started_ns=42");
  EXPECT_EQ(mao::service::join_detail("holding=0", shell, 511), "holding=0 heartbeat_s=0.5 started_ns=42");
  const std::string joined = mao::service::join_detail(std::string(600, 'x'), shell, 511);
  EXPECT_EQ(joined.size(), 511u);
  EXPECT_EQ(joined.substr(511 - shell.size()), shell);
  EXPECT_EQ(mao::service::parse_shell_keys(joined).started_ns, 42);
}

TEST(Roster, LostAfterThreeOfItsOwnHeartbeatPeriodsAndRetiredByALiveSuccessor) {
  Roster sut;
  sut.heard(instance("controller", 1, 10 * kS, 0.2));
  // 3 x 0.2 s = 0.6 s: at 0.59 s live, at 0.61 s LOST.
  EXPECT_TRUE(sut.lost_components(10 * kS + 590'000'000).empty());
  const auto lost = sut.lost_components(10 * kS + 610'000'000);
  ASSERT_EQ(lost.size(), 1u);
  EXPECT_EQ(lost[0].pid, 11);
  // Kept while nothing else is heard (never dropped).
  EXPECT_EQ(sut.lost_components(1000 * kS).size(), 1u);
  // A restarted controller (new incarnation) retires the lost one.
  sut.heard(instance("controller", 2, 1000 * kS));
  EXPECT_TRUE(sut.lost_components(1000 * kS).empty());
  EXPECT_EQ(sut.instances().size(), 1u);
  // A clean SHUTDOWN is gone, not lost.
  auto down = instance("controller", 2, 1001 * kS);
  down.shutdown = true;
  sut.heard(down);
  EXPECT_TRUE(sut.instances().empty());
  // Liveliness lost is LOST at once.
  sut.heard(instance("actuator", 3, 1002 * kS));
  sut.liveliness_lost("actuator", 3);
  EXPECT_EQ(sut.lost_components(1002 * kS).size(), 1u);
}

TEST(Roster, TheEarlierStartedInstanceIsSeniorAndOthersListsOnlyLiveOnes) {
  Roster sut;
  const auto first = instance("actuator", 9, 5 * kS, 0.2, /*started*/ 100);
  const auto second = instance("actuator", 3, 5 * kS, 0.2, /*started*/ 200);
  EXPECT_TRUE(mao::service::senior(first, second));
  EXPECT_FALSE(mao::service::senior(second, first));
  // The same start: the smaller incarnation, so both sides agree.
  auto tie = first;
  tie.started_ns = 200;
  EXPECT_TRUE(mao::service::senior(second, tie));
  sut.heard(second);
  sut.heard(first);
  const auto others = sut.others("actuator", 42, 5 * kS);
  ASSERT_EQ(others.size(), 2u);
  EXPECT_EQ(others[0].incarnation, 9u);  // senior first
  EXPECT_EQ(sut.others("actuator", 9, 5 * kS).size(), 1u);
  EXPECT_TRUE(sut.others("actuator", 42, 6 * kS).empty());  // both silent for 1 s > 0.6 s
  EXPECT_EQ(mao::service::describe(first), "obs1:19:0000000000000009");
}

TEST(StatusWriterTag, RoundTripsAndIsOnlyTakenForItsTelescope) {
  auto self = instance("actuator", 0xabcdef0123456789ULL, 0, 0.2, 1765000000000000000);
  const std::string tag = mao::service::status_writer_tag("nobeyama45m", self);
  EXPECT_EQ(tag,
            "mao-status telescope=nobeyama45m component=actuator incarnation=abcdef0123456789 "
            "started_ns=1765000000000000000 pid=" +
                std::to_string(self.pid) + " host=obs1");
  const auto back = mao::service::parse_status_writer_tag(tag, "nobeyama45m");
  ASSERT_TRUE(back.has_value());
  EXPECT_EQ(back->service, "actuator");
  EXPECT_EQ(back->incarnation, 0xabcdef0123456789ULL);
  EXPECT_EQ(back->started_ns, 1765000000000000000);
  EXPECT_EQ(back->pid, self.pid);
  EXPECT_EQ(back->host, "obs1");
  EXPECT_FALSE(mao::service::parse_status_writer_tag(tag, "other").has_value());
  EXPECT_FALSE(mao::service::parse_status_writer_tag("mao-shell telescope=nobeyama45m component=actuator",
                                                     "nobeyama45m")
                   .has_value());
  EXPECT_FALSE(mao::service::parse_status_writer_tag(
                   "mao-status telescope=nobeyama45m component=actuator incarnation=zz started_ns=1 pid=1 host=h",
                   "nobeyama45m")
                   .has_value());
}

TEST(Roster, BoundedInSize) {
  Roster sut;
  for (std::uint64_t i = 0; i < 3 * mao::service::kMaxRosterInstances; ++i) {
    std::string name = std::to_string(i);
    name.insert(0, 1, 'c');  // (not "c" + ...: GCC 12's -Wrestrict misfires on it)
    sut.heard(instance(name.c_str(), i + 1, static_cast<std::int64_t>(i) * kS));
  }
  EXPECT_EQ(sut.instances().size(), mao::service::kMaxRosterInstances);
}

}  // namespace
