#include "correlator/spectrum_assembler.hpp"

#include <bit>
#include <cstring>
#include <stdexcept>
#include <string>

namespace mao::correlator {

const char* to_string(PushStatus s) noexcept {
  switch (s) {
    case PushStatus::kAccepted: return "accepted";
    case PushStatus::kCompleted: return "completed";
    case PushStatus::kDuplicate: return "duplicate";
    case PushStatus::kLate: return "late";
    case PushStatus::kTruncated: return "truncated";
    case PushStatus::kOversized: return "oversized";
    case PushStatus::kUndecodable: return "undecodable";
    case PushStatus::kForeignThread: return "foreign thread";
    case PushStatus::kWrongIntegration: return "wrong integration";
  }
  return "unknown";
}

SpectrumAssembler::SpectrumAssembler(AssemblerConfig config) : config_(config) {
  if (config_.slots < 2) {
    throw std::invalid_argument("spectrum assembler: slots must be >= 2, got " + std::to_string(config_.slots));
  }
  if (config_.integration_ms && *config_.integration_ms != 5 && *config_.integration_ms != 10) {
    throw std::invalid_argument("spectrum assembler: integration must be 5 or 10 ms, got " +
                                std::to_string(*config_.integration_ms));
  }
  if (config_.thread_id && *config_.thread_id > 1023) {
    throw std::invalid_argument("spectrum assembler: thread id must be 0..1023, got " +
                                std::to_string(*config_.thread_id));
  }
  integration_ms_ = config_.integration_ms.value_or(0);
  slots_.resize(config_.slots);
  for (std::size_t i = 0; i < slots_.size(); ++i) slots_[i].buffer = i;
  spare_ = config_.slots;
  data_.assign((config_.slots + 1) * 2 * kSpectrumChannels, 0);
  retired_.resize(4 * config_.slots);
}

std::size_t SpectrumAssembler::in_flight() const noexcept {
  std::size_t n = 0;
  for (std::size_t i = 0; i < slots_.size(); ++i) n += (slots_[i].used && delivered_ != i) ? 1 : 0;
  return n;
}

SpectrumAssembler::Retired* SpectrumAssembler::find_retired(std::int64_t time_ns, std::uint32_t thread_id) noexcept {
  for (Retired& r : retired_) {
    if (r.used && r.time_ns == time_ns && r.thread_id == thread_id) return &r;
  }
  return nullptr;
}

const SpectrumView* SpectrumAssembler::retire(std::size_t slot, bool completed) noexcept {
  Slot& s = slots_[slot];
  retired_[retired_next_] = {s.time_ns, s.thread_id, completed, true, s.blocks};
  retired_next_ = (retired_next_ + 1) % retired_.size();
  if (completed) return nullptr;
  counters_.frames_lost += static_cast<std::uint64_t>(kBlocksPerSpectrum - std::popcount(s.blocks));
  s.used = false;
  if (!config_.deliver_partial) {
    ++counters_.spectra_dropped;
    return nullptr;
  }
  ++counters_.spectra_partial;
  // The data go out in this slot's buffer; the slot takes the spare one, so a
  // frame that reuses the slot now does not overwrite them.
  partial_view_.time_ns = s.time_ns;
  partial_view_.thread_id = s.thread_id;
  partial_view_.integration_ms = integration_ms_;
  partial_view_.blocks = s.blocks;
  partial_view_.iq = data_.data() + s.buffer * 2 * kSpectrumChannels;
  std::swap(s.buffer, spare_);
  return &partial_view_;
}

void SpectrumAssembler::release_delivered() noexcept {
  if (delivered_) {
    slots_[*delivered_].used = false;
    delivered_.reset();
  }
}

std::size_t SpectrumAssembler::open_slot(std::int64_t time_ns, std::uint32_t thread_id) noexcept {
  // The window is counted in spectra opened, not in time: a frame with a
  // corrupt time far in the future then costs one slot, not the stream.
  const std::uint64_t seq = ++opened_;
  std::size_t chosen = slots_.size();
  for (std::size_t i = 0; i < slots_.size(); ++i) {
    if (slots_[i].used && seq - slots_[i].opened >= slots_.size()) {
      if (const SpectrumView* p = retire(i, false)) evicted_ = p;
    }
  }
  for (std::size_t i = 0; i < slots_.size(); ++i) {
    if (!slots_[i].used) {
      chosen = i;
      break;
    }
    if (chosen == slots_.size() || slots_[i].opened < slots_[chosen].opened) chosen = i;
  }
  if (slots_[chosen].used) {  // fell out of the window: lost (cannot happen after the loop above; kept as a guard)
    if (const SpectrumView* p = retire(chosen, false)) evicted_ = p;
  }
  Slot& s = slots_[chosen];
  s.time_ns = time_ns;
  s.thread_id = thread_id;
  s.blocks = 0;
  s.opened = seq;
  s.used = true;
  return chosen;
}

PushResult SpectrumAssembler::push(const std::uint8_t* data, std::size_t size) noexcept {
  release_delivered();
  evicted_ = nullptr;
  ++counters_.datagrams;
  if (size < kFrameBytes) {
    ++counters_.truncated;
    return {PushStatus::kTruncated};
  }
  if (size > kFrameBytes) {
    ++counters_.oversized;
    return {PushStatus::kOversized};
  }
  const DecodeResult d = decode_frame(data, size);
  if (!d.ok()) {
    ++counters_.undecodable;
    counters_.last_decode_error = d.error;
    return {PushStatus::kUndecodable, d.error};
  }
  const FrameHeader& h = d.header;
  if (config_.thread_id && h.thread_id != *config_.thread_id) {
    ++counters_.foreign_thread;
    return {PushStatus::kForeignThread};
  }
  if (integration_ms_ == 0) integration_ms_ = h.integration_ms;
  if (h.integration_ms != integration_ms_) {
    ++counters_.wrong_integration;
    return {PushStatus::kWrongIntegration};
  }
  const std::int64_t t = h.sample_time_ns();
  std::size_t slot = slots_.size();
  if (slots_[last_slot_].used && slots_[last_slot_].time_ns == t && slots_[last_slot_].thread_id == h.thread_id) {
    slot = last_slot_;
  } else {
    for (std::size_t i = 0; i < slots_.size(); ++i) {
      if (slots_[i].used && slots_[i].time_ns == t && slots_[i].thread_id == h.thread_id) {
        slot = i;
        break;
      }
    }
  }
  if (slot == slots_.size()) {
    if (Retired* r = find_retired(t, h.thread_id)) {
      const std::uint64_t bit = std::uint64_t{1} << (h.channel_block - 1);
      if (r->completed || (r->blocks & bit) != 0) {  // held already, or came late before
        ++counters_.duplicates;
        return {PushStatus::kDuplicate};
      }
      // It did arrive: late, not lost (it was counted lost when its spectrum left).
      r->blocks |= bit;
      ++counters_.late;
      if (counters_.frames_lost > 0) --counters_.frames_lost;
      return {PushStatus::kLate};
    }
    slot = open_slot(t, h.thread_id);
  }
  last_slot_ = slot;
  Slot& s = slots_[slot];
  const std::uint64_t bit = std::uint64_t{1} << (h.channel_block - 1);
  if (s.blocks & bit) {  // (a new slot has no blocks: nothing was evicted here)
    ++counters_.duplicates;
    return {PushStatus::kDuplicate};
  }
  s.blocks |= bit;
  const std::int64_t window_ns = static_cast<std::int64_t>(slots_.size()) * h.integration_ms * 1'000'000;
  if (counters_.frames_accepted > 0 &&
      (t < newest_time_ns_ || (t == newest_time_ns_ && h.channel_block < newest_block_)) &&
      newest_time_ns_ - t <= window_ns) {
    ++counters_.reordered;
  } else {
    newest_time_ns_ = t;
    newest_block_ = h.channel_block;
  }
  std::int16_t* dst = data_.data() + s.buffer * 2 * kSpectrumChannels + (h.channel_block - 1) * 2 * kChannelsPerFrame;
  if constexpr (std::endian::native == std::endian::little) {
    std::memcpy(dst, data + kDataOffset, kDataBytes);
  } else {
    for (std::size_t i = 0; i < kChannelsPerFrame; ++i) read_frame_value(data, i, dst[2 * i], dst[2 * i + 1]);
  }
  ++counters_.frames_accepted;
  if (s.blocks != kAllBlocks) return {PushStatus::kAccepted, DecodeError::kNone, nullptr, evicted_};
  ++counters_.spectra_completed;
  retire(slot, true);
  delivered_ = slot;
  view_.time_ns = s.time_ns;
  view_.thread_id = s.thread_id;
  view_.integration_ms = integration_ms_;
  view_.blocks = kAllBlocks;
  view_.iq = data_.data() + s.buffer * 2 * kSpectrumChannels;
  return {PushStatus::kCompleted, DecodeError::kNone, &view_};
}

void SpectrumAssembler::flush() noexcept {
  release_delivered();
  const bool deliver = config_.deliver_partial;
  config_.deliver_partial = false;
  for (std::size_t i = 0; i < slots_.size(); ++i) {
    if (slots_[i].used) retire(i, false);
  }
  config_.deliver_partial = deliver;
}

const SpectrumView* SpectrumAssembler::deliver_oldest() noexcept {
  release_delivered();
  std::size_t oldest = slots_.size();
  for (std::size_t i = 0; i < slots_.size(); ++i) {
    if (slots_[i].used && (oldest == slots_.size() || slots_[i].time_ns < slots_[oldest].time_ns)) oldest = i;
  }
  if (oldest == slots_.size()) return nullptr;
  return retire(oldest, false);
}

bool SpectrumAssembler::in_flight_between(std::int64_t from_ns, std::int64_t to_ns) const noexcept {
  for (std::size_t i = 0; i < slots_.size(); ++i) {
    const Slot& s = slots_[i];
    if (s.used && delivered_ != i && s.time_ns >= from_ns && s.time_ns < to_ns) return true;
  }
  return false;
}

}  // namespace mao::correlator
