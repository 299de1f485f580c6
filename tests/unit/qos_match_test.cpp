// The RxO rules mao-spy applies to discovered writers and readers
// (dds_layer/qos_match.hpp), case by case against the DDS 1.4 table
// (2.2.3, column RxO: offered >= requested, deadline and lease offered <=
// requested, ownership equal) and the partition rule (one common name,
// fnmatch wildcards on one side). Cyclone's own verdicts for the same kinds
// of pairs are checked in spy_test (ListingShows...).

#include <gtest/gtest.h>

#include "dds_layer/qos_match.hpp"

namespace {

using namespace mao::dds_layer;

std::vector<std::string> sut(const QosSummary& w, const QosSummary& r) { return incompatible_policies(w, r); }

TEST(QosMatch, DefaultsMatch) {
  EXPECT_TRUE(sut({}, {}).empty());
  EXPECT_TRUE(match({}, "T", {}, "T").matched);
}

TEST(QosMatch, EachRxoPolicyIsNamedWithBothValues) {
  QosSummary w;
  QosSummary r;
  r.reliability = ReliabilityKind::kReliable;
  EXPECT_EQ(sut(w, r), std::vector<std::string>{"reliability: writer best-effort < reader reliable"});

  r = {};
  r.durability = DurabilityKind::kTransientLocal;
  EXPECT_EQ(sut(w, r), std::vector<std::string>{"durability: writer volatile < reader transient-local"});

  r = {};
  w.deadline_ns = 100'000'000;
  r.deadline_ns = 50'000'000;
  EXPECT_EQ(sut(w, r), std::vector<std::string>{"deadline: writer 100 ms > reader 50 ms"});
  r.deadline_ns = 100'000'000;  // equal is fine
  EXPECT_TRUE(sut(w, r).empty());
  w.deadline_ns = kInfinite;    // no deadline offered, one requested
  EXPECT_EQ(sut(w, r), std::vector<std::string>{"deadline: writer infinite > reader 100 ms"});

  w = {};
  r = {};
  r.liveliness = LivelinessKind::kManualByTopic;
  EXPECT_EQ(sut(w, r), std::vector<std::string>{"liveliness: writer automatic < reader manual-by-topic"});
  r = {};
  w.lease_duration_ns = 2'000'000'000;
  r.lease_duration_ns = 1'500'000'000;
  EXPECT_EQ(sut(w, r), std::vector<std::string>{"liveliness: writer lease 2 s > reader lease 1.5 s"});

  w = {};
  r = {};
  w.ownership = OwnershipKind::kExclusive;
  EXPECT_EQ(sut(w, r), std::vector<std::string>{"ownership: writer exclusive != reader shared"});

  w = {};
  r.destination_order = DestinationOrderKind::kBySourceTimestamp;
  EXPECT_EQ(sut(w, r),
            std::vector<std::string>{"destination_order: writer by-reception-timestamp < reader by-source-timestamp"});

  r = {};
  w.data_representation = {2};  // XCDR2 to a reader that accepts only XCDR1 (none listed)
  EXPECT_EQ(sut(w, r), std::vector<std::string>{"data_representation: writer XCDR2 not accepted by the reader"});
  r.data_representation = {0, 2};
  EXPECT_TRUE(sut(w, r).empty());
}

TEST(QosMatch, OfferingMoreThanRequestedMatches) {
  QosSummary w;
  w.reliability = ReliabilityKind::kReliable;
  w.durability = DurabilityKind::kTransientLocal;
  w.deadline_ns = 10'000'000;
  w.liveliness = LivelinessKind::kManualByParticipant;
  w.lease_duration_ns = 1'000'000'000;
  EXPECT_TRUE(sut(w, {}).empty());
}

TEST(QosMatch, SeveralIncompatiblePoliciesAreAllListed) {
  QosSummary w;
  QosSummary r;
  r.reliability = ReliabilityKind::kReliable;
  r.durability = DurabilityKind::kTransientLocal;
  r.deadline_ns = 1'000'000;
  EXPECT_EQ(sut(w, r).size(), 3u);
}

TEST(QosMatch, PartitionsNeedOneCommonNameWildcardsOnOneSide) {
  EXPECT_TRUE(partitions_match({}, {}));
  EXPECT_TRUE(partitions_match({}, {""}));  // the default partition is ""
  EXPECT_FALSE(partitions_match({"a"}, {}));
  EXPECT_TRUE(partitions_match({"x", "b"}, {"b"}));
  EXPECT_TRUE(partitions_match({"tel*"}, {"telescope45"}));
  EXPECT_TRUE(partitions_match({"telescope45"}, {"tel*"}));
  EXPECT_FALSE(partitions_match({"tel?"}, {"telescope45"}));
  QosSummary w;
  w.partitions = {"p"};
  QosSummary r;
  r.partitions = {"other"};
  const auto v = match(w, "T", r, "T");
  EXPECT_FALSE(v.matched);
  EXPECT_EQ(v.reasons, std::vector<std::string>{"partition: writer \"p\", reader \"other\" (no common name)"});
}

TEST(QosMatch, DifferentTypeNamesDoNotMatch) {
  const auto v = match({}, "a::A", {}, "b::B");
  EXPECT_FALSE(v.matched);
  EXPECT_EQ(v.reasons, std::vector<std::string>{"type: writer a::A, reader b::B"});
}

TEST(QosMatch, DurationsReadAsOperatorsWriteThem) {
  EXPECT_EQ(duration_text(kInfinite), "infinite");
  EXPECT_EQ(duration_text(1'500'000'000), "1.5 s");
  EXPECT_EQ(duration_text(12'500'000), "12.5 ms");
  EXPECT_EQ(duration_text(250'000), "250 us");
  EXPECT_EQ(duration_text(0), "0 s");
}

}  // namespace
