// --cpus: the CPU list parser (by hand) and pinning the test process itself
// (restored afterwards).

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "service/cpu_affinity.hpp"

namespace mao::service {
namespace {

std::string error_of(const std::string& text) {
  try {
    parse_cpu_list(text);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(CpuList, ParsesNumbersAndRangesAscendingOnce) {
  EXPECT_EQ(parse_cpu_list("2"), (std::vector<int>{2}));
  EXPECT_EQ(parse_cpu_list("0,2"), (std::vector<int>{0, 2}));
  EXPECT_EQ(parse_cpu_list("1-3"), (std::vector<int>{1, 2, 3}));
  EXPECT_EQ(parse_cpu_list("3,0-1,1"), (std::vector<int>{0, 1, 3}));
  EXPECT_EQ(parse_cpu_list("5-5"), (std::vector<int>{5}));
}

TEST(CpuList, BadListsAreNamed) {
  EXPECT_EQ(error_of(""), "--cpus: empty; give CPUs as e.g. 1 or 0,2-3");
  EXPECT_EQ(error_of("1,x"), "--cpus 1,x: 'x' is not a CPU number 0..1023");
  EXPECT_EQ(error_of("1,"), "--cpus 1,: '' is not a CPU number 0..1023");
  EXPECT_EQ(error_of("-1"), "--cpus -1: '' is not a CPU number 0..1023");
  EXPECT_EQ(error_of("1024"), "--cpus 1024: '1024' is not a CPU number 0..1023");
  EXPECT_EQ(error_of("3-1"), "--cpus 3-1: range '3-1' runs backwards");
  EXPECT_EQ(error_of("1 "), "--cpus 1 : '1 ' is not a CPU number 0..1023");
}

TEST(CpuAffinity, PinsTheProcessAndRefusesACpuItDoesNotHave) {
  const auto before = cpu_affinity();
  ASSERT_FALSE(before.empty());
  set_cpu_affinity({before.front()});
  EXPECT_EQ(cpu_affinity(), (std::vector<int>{before.front()}));
  try {
    set_cpu_affinity({1023});  // no machine this runs on has 1024 CPUs
    ADD_FAILURE() << "CPU 1023 accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()).rfind("--cpus 1023: refused: ", 0), 0u) << e.what();
  }
  EXPECT_EQ(cpu_affinity(), (std::vector<int>{before.front()})) << "a refused pinning changes nothing";
  set_cpu_affinity(before);
  EXPECT_EQ(cpu_affinity(), before);
}

}  // namespace
}  // namespace mao::service
