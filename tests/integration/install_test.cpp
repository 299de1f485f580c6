// The Debian package: built by CPack from this build tree, unpacked into a
// fresh root with dpkg -x (no dpkg database, no root's /usr touched), and the
// loop run from the unpacked binaries with the unpacked default
// configuration (/etc/mao from deploy/sites/single-host.toml: loopback), from
// a working directory outside the source tree: the binaries find their
// profiles and scenarios embedded, and the installed files by path.

#include <gtest/gtest.h>

#include <filesystem>
#include <memory>

#include "../unit/tool_run.hpp"
#include "instance_env.hpp"
#include "loop_helpers.hpp"
#include "paper_fast_checks.hpp"
#include "service_process.hpp"
#include "test_bus.hpp"

namespace mao::testing {
namespace {

namespace fs = std::filesystem;

constexpr int kDomain = 124;  // the installed configuration says domain 0: moved to this test's own

TEST(Install, TheDebUnpackedIntoAFreshRootRunsTheLoopWithItsOwnConfiguration) {
  const auto logs = log_dir("install");
  const fs::path work = fresh_dir("mao-install", "deb");
  const fs::path root = work / "root";

  // The package is Debian's layout only when this tree was configured for
  // /usr (cmake/install.cmake): an older tree's cache may still say /usr/local.
  const std::string cache = slurp(fs::path(MAO_BINARY_DIR) / "CMakeCache.txt");
  ASSERT_NE(cache.find("CMAKE_INSTALL_PREFIX:PATH=/usr\n"), std::string::npos)
      << "this build tree (" << MAO_BINARY_DIR << ") is configured with another CMAKE_INSTALL_PREFIX than /usr; "
      << "reconfigure it with -DCMAKE_INSTALL_PREFIX=/usr to build the package";

  // Build the package from this tree (CPack runs the install rules).
  const auto pack = run_command_logged("cpack", "-G DEB --config " + std::string(MAO_BINARY_DIR) +
                                                    "/CPackConfig.cmake -B " + (work / "pkg").string(),
                                       logs / "cpack.log", 400);
  ASSERT_EQ(pack.exit_code, 0) << pack.output;
  fs::path deb;
  for (const auto& e : fs::directory_iterator(work / "pkg")) {
    if (e.path().extension() == ".deb") deb = e.path();
  }
  ASSERT_FALSE(deb.empty()) << "no .deb in " << (work / "pkg") << ": " << pack.output;
  // Its dependencies are Debian's runtime packages, found by dpkg-shlibdeps (Cyclone DDS is libddsc0debian).
  const auto depends = run_command_logged("dpkg-deb", "-f " + deb.string() + " Depends", logs / "depends.log", 30);
  ASSERT_EQ(depends.exit_code, 0) << depends.output;
  for (const char* package : {"libddsc0debian", "libspdlog", "libfmt", "libstdc++6", "libc6"}) {
    EXPECT_NE(depends.output.find(package), std::string::npos) << "Depends: " << depends.output;
  }
  const auto unpack = run_command_logged("dpkg", "-x " + deb.string() + " " + root.string(), logs / "dpkg-x.log", 60);
  ASSERT_EQ(unpack.exit_code, 0) << unpack.output;

  // Where each part went.
  for (const char* file :
       {"usr/bin/mao-controller", "usr/bin/mao-actuator", "usr/bin/mao-sensor-bridge", "usr/bin/mao-homology",
        "usr/bin/mao-scenario-player", "usr/bin/maoctl", "usr/bin/mao-monitor", "usr/bin/mao-record", "usr/bin/mao-sim",
        "usr/bin/mao-site", "etc/mao/cyclonedds.xml", "etc/mao/instances/controller.env", "etc/mao/units.txt",
        "etc/mao/services/controller.toml", "usr/share/mao/profiles/nobeyama45m-2024.toml",
        "usr/share/mao/scenarios/paper.toml", "usr/share/mao/sites/nobeyama45m.toml",
        "usr/lib/systemd/system/mao-controller@.service", "usr/lib/systemd/system/mao-record@.service"}) {
    EXPECT_TRUE(fs::exists(root / file)) << file << " not in the package";
  }
  const std::string unit = slurp(root / "usr/lib/systemd/system/mao-controller@.service");
  EXPECT_NE(unit.find("EnvironmentFile=/etc/mao/instances/%i.env"), std::string::npos) << unit;
  EXPECT_NE(unit.find("ExecStart=/usr/bin/mao-controller $MAO_ARGS"), std::string::npos) << unit;
  EXPECT_NE(unit.find("Restart=on-failure"), std::string::npos) << unit;
  const std::string xml = slurp(root / "etc/mao/cyclonedds.xml");
  EXPECT_NE(xml.find("<NetworkInterface name=\"lo\" multicast=\"false\"/>"), std::string::npos) << xml;

  // The installed mao-sim finds its embedded profiles, and an installed one by path.
  const auto list = run_command_logged("env", "-C / " + (root / "usr/bin/mao-sim").string() + " --list", logs / "sim-list.log", 30);
  EXPECT_EQ(list.exit_code, 0) << list.output;
  EXPECT_NE(list.output.find("nobeyama45m-paper-fast"), std::string::npos) << list.output;
  const auto sim = run_command_logged(
      "env",
      "-C / " + (root / "usr/bin/mao-sim").string() + " --profile " + (root / "usr/share/mao/profiles/nobeyama45m-paper.toml").string() +
          " --scenario " + (root / "usr/share/mao/scenarios/paper.toml").string() + " --no-plot --out " + (work / "sim").string(),
      logs / "sim.log", 60);
  EXPECT_EQ(sim.exit_code, 0) << sim.output;
  EXPECT_TRUE(fs::exists(work / "sim" / "run.csv"));

  // The loop: each instance's installed settings, the installed Cyclone
  // configuration (as /etc/mao would be on the host: here under the root),
  // the working directory /.
  const std::string uri = "file://" + (root / "etc/mao/cyclonedds.xml").string();
  ::setenv("CYCLONEDDS_URI", uri.c_str(), 1);
  auto start = [&](const std::string& instance, std::vector<std::string> extra = {}) {
    InstanceEnv env = read_instance_env(root / "etc/mao/instances" / (instance + ".env"));
    EXPECT_EQ(env.uri, "file:///etc/mao/cyclonedds.xml") << instance;
    replace_option(env.args, "--domain", std::to_string(kDomain));
    std::vector<std::string> args;
    for (const auto& a : env.args) {
      if (a != "--loop") args.push_back(a);  // the installed player loops; the test plays the scenario once
    }
    return std::make_unique<ServiceProcess>((root / "usr/bin" / env.binary).string(), plus(args, extra),
                                            logs / (instance + ".log"), 120,
                                            std::vector<std::string>{"env", "-C", "/", "CYCLONEDDS_URI=" + uri});
  };
  TestBus bus(kDomain);
  auto homology = start("homology");
  auto actuator = start("actuator");
  auto controller = start("controller");
  auto bridge = start("sensor-bridge");
  const bool up = loop_services_reported(bus, 20.0);
  ASSERT_TRUE(up) << "the installed services did not report within 20 s; logs in " << logs;
  auto player = start("scenario-player", {"--start-delay", "0.5"});
  bus.poll_until([&] { return !player->running(); }, 40.0);
  bus.poll_for(0.3);
  expect_paper_fast_run(bus, logs);
  fs::remove_all(work);
}

}  // namespace
}  // namespace mao::testing
