#pragma once
// What a service does with every sample it writes: the header each mao
// sample carries (idl/mao.idl: telescope_id, sequence_number,
// writer_incarnation, source_time_ns), and the write, its failure logged and
// its success counted in the shell's samples_out (the status's).
//
// Included by the services' sources only.

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>

#include "dds_layer/clock.hpp"
#include "dds_layer/fixed_text.hpp"
#include "service/service_shell.hpp"

namespace mao::service {

// Fills a sample's header: the telescope (truncated to the IDL's string),
// the writer's sequence number, the writer's incarnation (default: this
// process's, so that a restarted writer's numbers from 1 are told apart) and
// the source time, ns since the Unix epoch.
template <class Sample>
void stamp(Sample& s, const std::string& telescope_id, std::uint64_t sequence, std::int64_t source_time_ns,
           std::uint64_t incarnation = dds_layer::process_incarnation()) {
  dds_layer::copy_name(s.telescope_id, telescope_id);
  s.sequence_number = sequence;
  s.writer_incarnation = incarnation;
  s.source_time_ns = source_time_ns;
}

// The same for a sample that answers another (an EPL sample's command, an
// elevation's homology correction): the telescope id copied as it came.
template <class Sample, std::size_t N>
void stamp(Sample& s, const char (&telescope_id)[N], std::uint64_t sequence, std::int64_t source_time_ns) {
  static_assert(sizeof s.telescope_id == N, "the IDL's telescope_id on both samples");
  std::memcpy(s.telescope_id, telescope_id, N);
  s.sequence_number = sequence;
  s.writer_incarnation = dds_layer::process_incarnation();
  s.source_time_ns = source_time_ns;
}

// Writes `sample`: a write that fails is logged (warn, "<what> write
// failed"), one that does not is counted in samples_out. Returns whether it
// was written. (A write deferred to the outbox returns as written; its
// failure is counted there: dds_layer/events.hpp.)
template <class Writer, class Sample>
bool write_counted(ServiceShell& shell, const Writer& writer, const Sample& sample, const char* what) {
  if (writer.write(sample) < 0) {
    shell.log().warn("{} write failed", what);
    return false;
  }
  ++shell.counters().samples_out;
  return true;
}

}  // namespace mao::service
