// safety::SampleGate: each rule on hand-made sample sequences (times in ns,
// limits in s; every expected verdict worked out from the rules in
// sample_gate.hpp by hand).
#include "safety/sample_gate.hpp"

#include <gtest/gtest.h>

#include <set>
#include <stdexcept>

namespace mao::safety {
namespace {

constexpr std::int64_t kMs = 1'000'000;
constexpr std::int64_t kS = 1'000'000'000;
constexpr std::int64_t kT0 = 1'765'000'000 * kS;  // some time in 2025
constexpr std::uint64_t kWriter = 0xabc, kOther = 0xdef;

GateLimits limits() { return {.max_future_s = 0.05, .max_age_s = 0.015, .takeover_s = 0.02}; }

TEST(SampleGate, OneSampleFromTheFutureIsRefusedAndNeverBecomesTheReference) {
  // The failing case of issue 9: one sample stamped +1 day, then the real
  // stream at 100 Hz. On main every later sample was "not newer".
  SampleGate sut(limits());
  ASSERT_EQ(sut.admit(kWriter, 1, kT0, kT0), Verdict::kNewWriter);
  EXPECT_EQ(sut.admit(kWriter, 2, kT0 + 86'400 * kS, kT0 + 10 * kMs), Verdict::kFromFuture);
  EXPECT_NEAR(sut.last_time_offset_s(), 86'400.0 - 0.010, 1e-6);
  for (std::uint64_t k = 3; k < 103; ++k) {
    const std::int64_t t = kT0 + static_cast<std::int64_t>(k - 1) * 10 * kMs;
    EXPECT_EQ(sut.admit(kWriter, k, t, t + kMs), Verdict::kAccepted) << "sample " << k;
  }
  EXPECT_EQ(sut.count(Verdict::kFromFuture), 1u);
  EXPECT_EQ(sut.count(Verdict::kAccepted), 100u);
  EXPECT_EQ(sut.refused(), 1u);
}

TEST(SampleGate, TheSkewBoundIsInclusive) {
  SampleGate sut(limits());
  EXPECT_EQ(sut.admit(kWriter, 1, kT0 + 50 * kMs, kT0), Verdict::kNewWriter);  // exactly 0.05 s ahead: allowed
  EXPECT_EQ(sut.admit(kWriter, 2, kT0 + 60 * kMs + 1, kT0 + 10 * kMs), Verdict::kFromFuture);  // 1 ns more
}

TEST(SampleGate, ASampleOlderThanItsAgeBoundIsRefused) {
  SampleGate sut(limits());
  EXPECT_EQ(sut.admit(kWriter, 1, kT0 - 16 * kMs, kT0), Verdict::kTooOld);  // 16 ms > 15 ms
  EXPECT_FALSE(sut.have_writer());
  EXPECT_EQ(sut.admit(kWriter, 2, kT0 - 15 * kMs, kT0), Verdict::kNewWriter);  // exactly 15 ms: allowed
  EXPECT_NEAR(sut.last_time_offset_s(), -0.016, 1e-9);
}

TEST(SampleGate, OrderIsJudgedWithinOneIncarnation) {
  SampleGate sut(limits());
  ASSERT_EQ(sut.admit(kWriter, 10, kT0, kT0), Verdict::kNewWriter);
  EXPECT_EQ(sut.admit(kWriter, 10, kT0 + kMs, kT0 + kMs), Verdict::kNotNewer);  // same sequence
  EXPECT_EQ(sut.admit(kWriter, 11, kT0, kT0 + kMs), Verdict::kNotNewer);        // same time
  EXPECT_EQ(sut.admit(kWriter, 9, kT0 + 2 * kMs, kT0 + 2 * kMs), Verdict::kNotNewer);
  EXPECT_EQ(sut.admit(kWriter, 11, kT0 + 2 * kMs, kT0 + 2 * kMs), Verdict::kAccepted);
  EXPECT_EQ(sut.last_sequence(), 11u);
  EXPECT_EQ(sut.last_source_time_ns(), kT0 + 2 * kMs);
}

TEST(SampleGate, ARestartedWriterTakesOverAfterTheOldOneFellSilent) {
  // The failing case of issue 9: a new controller counts from 1 again; on
  // main the actuator refused it until its sequence passed the old one.
  SampleGate sut(limits());
  ASSERT_EQ(sut.admit(kWriter, 1453, kT0, kT0), Verdict::kNewWriter);
  // 20 ms of silence is not yet more than takeover_s: still the old writer's stream.
  EXPECT_EQ(sut.admit(kOther, 1, kT0 + 20 * kMs, kT0 + 20 * kMs), Verdict::kSecondWriter);
  EXPECT_EQ(sut.admit(kOther, 2, kT0 + 21 * kMs, kT0 + 21 * kMs), Verdict::kNewWriter);
  EXPECT_EQ(sut.writer(), kOther);
  EXPECT_EQ(sut.admit(kOther, 3, kT0 + 31 * kMs, kT0 + 31 * kMs), Verdict::kAccepted);
  // The old writer coming back is now the second one.
  EXPECT_EQ(sut.admit(kWriter, 1454, kT0 + 32 * kMs, kT0 + 32 * kMs), Verdict::kSecondWriter);
}

TEST(SampleGate, TwoLiveWritersAreNotInterleaved) {
  // Two writers at 100 Hz, interleaved: the first keeps the stream, every
  // sample of the second is refused and reported.
  SampleGate sut(limits());
  for (std::uint64_t k = 1; k <= 50; ++k) {
    const std::int64_t t = kT0 + static_cast<std::int64_t>(k) * 10 * kMs;
    EXPECT_TRUE(accepted(sut.admit(kWriter, k, t, t)));
    EXPECT_EQ(sut.admit(kOther, k, t + 5 * kMs, t + 5 * kMs), Verdict::kSecondWriter);
  }
  EXPECT_EQ(sut.count(Verdict::kSecondWriter), 50u);
  EXPECT_EQ(sut.last_second_writer(), kOther);
  EXPECT_TRUE(sut.second_writer_seen_within(0.001, kT0 + 505 * kMs));
  EXPECT_FALSE(sut.second_writer_seen_within(0.001, kT0 + 507 * kMs));
}

TEST(SampleGate, ARefusedSampleChangesNothing) {
  SampleGate sut(limits());
  ASSERT_EQ(sut.admit(kWriter, 5, kT0, kT0), Verdict::kNewWriter);
  sut.admit(kWriter, 6, kT0 + 3600 * kS, kT0 + kMs);  // future
  sut.admit(kWriter, 7, kT0 - 3600 * kS, kT0 + kMs);  // too old
  sut.admit(kOther, 1, kT0 + kMs, kT0 + kMs);         // second writer
  EXPECT_EQ(sut.writer(), kWriter);
  EXPECT_EQ(sut.last_sequence(), 5u);
  EXPECT_EQ(sut.last_source_time_ns(), kT0);
  // Sequence 6 was refused, so it is still newer than the reference.
  EXPECT_EQ(sut.admit(kWriter, 6, kT0 + 2 * kMs, kT0 + 2 * kMs), Verdict::kAccepted);
}

TEST(SampleGate, ForgetMakesTheNextSampleAFirstOne) {
  SampleGate sut(limits());
  ASSERT_EQ(sut.admit(kWriter, 100, kT0, kT0), Verdict::kNewWriter);
  sut.forget();
  EXPECT_EQ(sut.admit(kOther, 1, kT0 + kMs, kT0 + kMs), Verdict::kNewWriter);
}

// The shell's evidence, by hand: the incarnations gone and accepted.
struct Evidence final : WriterEvidence {
  std::set<std::uint64_t> gone_, accepted_;
  bool gone(std::uint64_t i, std::int64_t) const noexcept override { return gone_.count(i) > 0; }
  bool accepted(std::uint64_t i, std::int64_t) const noexcept override { return accepted_.count(i) > 0; }
};

TEST(SampleGate, APauseShorterThanTheTakeOverTimeHandsNothingToASecondWriter) {
  // Issue 24, item 2: EPL at 100 Hz (T = 10 ms), a second writer refused
  // all along; the first pauses 50 ms (a stall). On main the second took
  // the stream after 1.5 T and the first was then refused as "second".
  Evidence none;
  SampleGate sut({.max_future_s = 0.05, .max_age_s = 0.03, .takeover_s = 1.5}, &none);
  std::uint64_t k = 1;
  std::int64_t t = kT0;
  for (; k <= 20; ++k, t += 10 * kMs) {
    EXPECT_TRUE(accepted(sut.admit(kWriter, k, t, t)));
    EXPECT_EQ(sut.admit(kOther, k, t + 5 * kMs, t + 5 * kMs), Verdict::kSecondWriter);
  }
  for (std::int64_t p = 0; p < 50 * kMs; p += 5 * kMs) {  // the pause: only the second writes
    EXPECT_EQ(sut.admit(kOther, k + static_cast<std::uint64_t>(p / kMs), t + p, t + p), Verdict::kSecondWriter);
  }
  t += 50 * kMs;
  for (std::uint64_t j = 0; j < 20; ++j, ++k, t += 10 * kMs) {
    EXPECT_EQ(sut.admit(kWriter, k, t, t), Verdict::kAccepted) << "the first writer, after its pause";
    EXPECT_EQ(sut.admit(kOther, 100 + k, t + 5 * kMs, t + 5 * kMs), Verdict::kSecondWriter);
  }
  EXPECT_EQ(sut.writer(), kWriter);
  EXPECT_EQ(sut.count(Verdict::kNewWriter), 1u);
}

TEST(SampleGate, AWriterGoneByTheShellsEvidenceIsReplacedAtOnce) {
  Evidence evidence;
  SampleGate sut({.max_future_s = 0.05, .max_age_s = 1.0, .takeover_s = 1.5}, &evidence);
  ASSERT_EQ(sut.admit(kWriter, 7, kT0, kT0), Verdict::kNewWriter);
  EXPECT_EQ(sut.admit(kOther, 1, kT0 + 10 * kMs, kT0 + 10 * kMs), Verdict::kSecondWriter);
  evidence.gone_.insert(kWriter);  // its process LOST or shut down
  EXPECT_EQ(sut.admit(kOther, 2, kT0 + 20 * kMs, kT0 + 20 * kMs), Verdict::kNewWriter);
  EXPECT_EQ(sut.last_takeover(), TakeOver::kGone);
  EXPECT_EQ(sut.writer(), kOther);
}

TEST(SampleGate, AWriterAnOperatorAcceptedTakesOverFromALiveOne) {
  Evidence evidence;
  SampleGate sut({.max_future_s = 0.05, .max_age_s = 1.0, .takeover_s = 1.5}, &evidence);
  ASSERT_EQ(sut.admit(kWriter, 7, kT0, kT0), Verdict::kNewWriter);
  EXPECT_EQ(sut.admit(kOther, 1, kT0 + 5 * kMs, kT0 + 5 * kMs), Verdict::kSecondWriter);
  EXPECT_EQ(sut.admit(kWriter, 8, kT0 + 10 * kMs, kT0 + 10 * kMs), Verdict::kAccepted);
  evidence.accepted_.insert(kOther);
  EXPECT_EQ(sut.admit(kOther, 2, kT0 + 15 * kMs, kT0 + 15 * kMs), Verdict::kNewWriter);
  EXPECT_EQ(sut.last_takeover(), TakeOver::kAccepted);
  EXPECT_EQ(sut.admit(kWriter, 9, kT0 + 20 * kMs, kT0 + 20 * kMs), Verdict::kSecondWriter) << "the old one now";
}

TEST(SampleGate, SilenceBeyondTheTakeOverTimeIsEvidenceTooAndSaysSo) {
  SampleGate sut({.max_future_s = 0.05, .max_age_s = 10.0, .takeover_s = 1.5});
  ASSERT_EQ(sut.admit(kWriter, 7, kT0, kT0), Verdict::kNewWriter);
  EXPECT_EQ(sut.admit(kOther, 1, kT0 + 1500 * kMs, kT0 + 1500 * kMs), Verdict::kSecondWriter) << "1.5 s: not more";
  EXPECT_EQ(sut.admit(kOther, 2, kT0 + 1501 * kMs, kT0 + 1501 * kMs), Verdict::kNewWriter);
  EXPECT_EQ(sut.last_takeover(), TakeOver::kSilent);
}

TEST(SampleGate, BadLimitsAreRefusedByName) {
  EXPECT_THROW(SampleGate({.max_future_s = -1.0, .max_age_s = 1.0, .takeover_s = 1.0}), std::invalid_argument);
  try {
    SampleGate({.max_future_s = 0.0, .max_age_s = 1.0, .takeover_s = 0.0});
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("takeover_s"), std::string::npos) << e.what();
  }
  EXPECT_THROW(SampleGate({.max_future_s = 0.0, .max_age_s = 0.0, .takeover_s = 1.0}), std::invalid_argument);
}

}  // namespace
}  // namespace mao::safety
