#pragma once
// Folds VDIF frames (one per datagram) into spectra of 16384 channels.
//
// A spectrum is keyed by (sample time, thread id) and needs all 64 channel
// blocks. Up to `slots` spectra are in flight at once in a ring allocated at
// construction; push() never allocates, throws or logs.
//
// What happens to each datagram (AssemblerCounters counts every outcome):
// - reordered within the window: fine, blocks land in their slot;
// - duplicated block of an in-flight or already delivered spectrum: counted
//   (`duplicates`), ignored;
// - lost: a spectrum that cannot complete falls out of the window when
//   `slots` newer spectra have been opened since it was (the oldest in flight
//   is evicted to make room). It is dropped (`spectra_dropped`), or, with
//   deliver_partial, delivered incomplete with its block mask
//   (`spectra_partial`, PushResult::partial); either way its missing blocks
//   count as `frames_lost`, and a block that comes after all counts as
//   `late` and no longer as lost (frames_lost: blocks never received; a
//   late block that comes twice is a duplicate);
// - truncated / oversized (size != 1312): `truncated` / `oversized`;
// - undecodable header (invalid flag, bad block, ...): `undecodable`, with the
//   last reason kept in `last_decode_error`;
// - foreign: wrong thread id (if one is configured): `foreign_thread`; wrong
//   integration length (the configured one, or the first one seen): `wrong_integration`.
//
// - reordered: a stored frame older than the newest stored before it, by at
//   most the window (slots integrations); a frame older by more re-anchors
//   the reference instead (the newest was a corrupt time or the stream went
//   back), so one frame with a far-future time does not make every later
//   frame count as reordered.
//
// A completed spectrum is returned by push() as a SpectrumView into the ring;
// it stays valid until the next push(), deliver_oldest() or flush(). A
// partial one (deliver_partial) likewise; the ring has one spare buffer so an
// evicted spectrum's data survive the frame that evicted it.

#include <complex>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include "correlator/vdif.hpp"

namespace mao::correlator {

// One spectrum: 16384 channels as int16 (re, im) interleaved, host order.
// Only the channel blocks whose bit is set in `blocks` hold data (all of
// them for a complete spectrum); block b (1..64) is bit b-1 and holds
// channels (b-1) x 256 .. b x 256 - 1.
struct SpectrumView {
  static constexpr std::uint64_t kAllBlocks = ~std::uint64_t{0};
  std::int64_t time_ns = 0;  // sample time, UTC ns (start of the integration)
  std::uint32_t thread_id = 0;
  std::uint32_t integration_ms = 0;
  const std::int16_t* iq = nullptr;  // 2 x kSpectrumChannels values
  std::uint64_t blocks = kAllBlocks;

  bool complete() const noexcept { return blocks == kAllBlocks; }

  std::complex<float> channel(int k) const noexcept {
    return {static_cast<float>(iq[2 * k]), static_cast<float>(iq[2 * k + 1])};
  }
  std::int64_t integration_ns() const noexcept { return static_cast<std::int64_t>(integration_ms) * 1'000'000; }
};

struct AssemblerConfig {
  std::optional<std::uint32_t> thread_id = std::nullopt;       // accept only this thread; nullopt = any
  std::optional<std::uint32_t> integration_ms = std::nullopt;  // 5 or 10; nullopt = lock to the first frame seen
  std::size_t slots = 8;                        // spectra in flight (>= 2)
  bool deliver_partial = false;                 // deliver spectra that fall out of the window incomplete
};

struct AssemblerCounters {
  std::uint64_t datagrams = 0;          // every push()
  std::uint64_t frames_accepted = 0;    // blocks stored into a spectrum
  std::uint64_t spectra_completed = 0;  // delivered
  std::uint64_t spectra_dropped = 0;    // incomplete, fell out of the window (or flushed), not delivered
  std::uint64_t spectra_partial = 0;    // incomplete, delivered so (deliver_partial)
  std::uint64_t duplicates = 0;
  std::uint64_t late = 0;               // block of a spectrum already dropped
  std::uint64_t frames_lost = 0;        // blocks missing from the dropped spectra
  std::uint64_t reordered = 0;          // stored frames older than one stored before them
  std::uint64_t truncated = 0;          // shorter than 1312 bytes
  std::uint64_t oversized = 0;          // longer than 1312 bytes
  std::uint64_t undecodable = 0;
  std::uint64_t foreign_thread = 0;
  std::uint64_t wrong_integration = 0;
  DecodeError last_decode_error = DecodeError::kNone;
};

enum class PushStatus : std::uint8_t {
  kAccepted,   // stored; spectrum not complete yet
  kCompleted,  // stored and the spectrum is complete: PushResult::spectrum
  kDuplicate,
  kLate,
  kTruncated,
  kOversized,
  kUndecodable,
  kForeignThread,
  kWrongIntegration,
};
const char* to_string(PushStatus s) noexcept;

struct PushResult {
  PushStatus status = PushStatus::kAccepted;
  DecodeError error = DecodeError::kNone;  // for kUndecodable
  const SpectrumView* spectrum = nullptr;  // for kCompleted
  // With deliver_partial: an older spectrum that this datagram pushed out of
  // the window incomplete (never together with `spectrum`).
  const SpectrumView* partial = nullptr;
};

class SpectrumAssembler {
 public:
  // Throws std::invalid_argument for slots < 2 or an integration length not 5/10.
  explicit SpectrumAssembler(AssemblerConfig config = {});

  PushResult push(const std::uint8_t* data, std::size_t size) noexcept;

  // Drops every spectrum in flight (counted as dropped), e.g. at end of stream.
  void flush() noexcept;
  // Ends the oldest (by time) spectrum in flight now and, with
  // deliver_partial, returns it incomplete (valid until the next push(),
  // deliver_oldest() or flush()); nullptr when none is in flight. Without
  // deliver_partial it is dropped and nullptr returned.
  const SpectrumView* deliver_oldest() noexcept;
  // Whether a spectrum with from_ns <= time < to_ns is in flight (not delivered).
  bool in_flight_between(std::int64_t from_ns, std::int64_t to_ns) const noexcept;

  const AssemblerCounters& counters() const noexcept { return counters_; }
  std::size_t in_flight() const noexcept;
  // The integration length in use (0 until locked, when not configured).
  std::uint32_t integration_ms() const noexcept { return integration_ms_; }

 private:
  struct Slot {
    std::size_t buffer = 0;    // which of the slots + 1 buffers holds its data
    std::int64_t time_ns = 0;
    std::uint32_t thread_id = 0;
    std::uint64_t blocks = 0;  // bit b-1 set when block b stored
    std::uint64_t opened = 0;  // sequence number of opening
    bool used = false;
  };
  struct Retired {
    std::int64_t time_ns = 0;
    std::uint32_t thread_id = 0;
    bool completed = false;
    bool used = false;
    std::uint64_t blocks = 0;  // held when it was retired, and the late ones since
  };
  static constexpr std::uint64_t kAllBlocks = SpectrumView::kAllBlocks;

  std::size_t open_slot(std::int64_t time_ns, std::uint32_t thread_id) noexcept;
  // Retires a slot: completed, or incomplete (dropped, or with deliver_partial
  // handed out through partial_view_ and its buffer swapped with the spare).
  // Returns the partial view, or nullptr.
  const SpectrumView* retire(std::size_t slot, bool completed) noexcept;
  void release_delivered() noexcept;
  Retired* find_retired(std::int64_t time_ns, std::uint32_t thread_id) noexcept;

  AssemblerConfig config_;
  std::uint32_t integration_ms_ = 0;
  std::vector<Slot> slots_;
  std::vector<std::int16_t> data_;  // (slots + 1) x 2 x kSpectrumChannels
  std::size_t spare_ = 0;           // the buffer no slot owns
  std::vector<Retired> retired_;    // ring of recently finished keys
  std::size_t retired_next_ = 0;
  std::size_t last_slot_ = 0;
  std::optional<std::size_t> delivered_;  // freed at the next push
  std::uint64_t opened_ = 0;
  std::int64_t newest_time_ns_ = 0;     // (time, block) of the newest stored frame
  std::uint32_t newest_block_ = 0;
  SpectrumView view_;
  SpectrumView partial_view_;
  const SpectrumView* evicted_ = nullptr;  // set by open_slot for push()
  AssemblerCounters counters_;
};

}  // namespace mao::correlator
