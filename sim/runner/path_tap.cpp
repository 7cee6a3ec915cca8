#include "sim/runner/path_tap.hpp"

#include <algorithm>
#include <cstring>

#include "shared/protocol/path_codec.hpp"
#include "shared/protocol/payload_kind.hpp"

namespace muitare::sim {
namespace {

constexpr size_t kHeader = protocol::kPathHeaderBytes;  // kind .. sequence: never corrupted

uint32_t read_u32(const uint8_t* p) {
  return static_cast<uint32_t>(p[0]) | static_cast<uint32_t>(p[1]) << 8 | static_cast<uint32_t>(p[2]) << 16 |
         static_cast<uint32_t>(p[3]) << 24;
}
uint16_t read_u16(const uint8_t* p) { return static_cast<uint16_t>(p[0] | p[1] << 8); }

}  // namespace

PathTap::PathTap(can::Port& inner, protocol::NodeId agent, protocol::NodeId server, double corrupt_probability,
                 uint64_t seed)
    : inner_(inner),
      watched_id_(protocol::isotp_id(agent, server)),
      corrupt_probability_(corrupt_probability),
      rng_(seed ^ (0xC0FFEEull * (agent + 1))) {}

can::ReceiveResult PathTap::receive(can::Frame& out, TimeUs* timestamp_us) {
  TimeUs stamp = 0;
  const can::ReceiveResult r = inner_.receive(out, &stamp);
  if (timestamp_us != nullptr) *timestamp_us = stamp;
  if (r == can::ReceiveResult::kFrame && can::is_extended(out) && can::raw_id(out) == watched_id_ && out.len > 0)
    on_frame(out, stamp);
  return r;
}

void PathTap::on_frame(can::Frame& f, TimeUs stamp) {
  const uint8_t pci = f.data[0] >> 4;
  const size_t dl = f.len;
  if (pci == 0) {  // single frame (9.6.2; the SF_DL escape above 8 bytes)
    size_t len = f.data[0] & 0x0F, off = 1;
    if (dl > 8) {
      if (dl < 2) return;
      len = f.data[1];
      off = 2;
    }
    if (len == 0 || len > dl - off) return;  // malformed: the receiver drops it too
    start(len, len, len);
    take_bytes(f, off, len);
    complete(stamp);
  } else if (pci == 1) {  // first frame (9.6.3; the 32-bit FF_DL escape)
    if (dl < 8) return;
    size_t len = static_cast<size_t>(f.data[0] & 0x0F) << 8 | f.data[1], off = 2;
    if (len == 0) {
      len = static_cast<size_t>(f.data[2]) << 24 | static_cast<size_t>(f.data[3]) << 16 |
            static_cast<size_t>(f.data[4]) << 8 | f.data[5];
      off = 6;
    }
    start(len, dl - off, dl - 1);
    take_bytes(f, off, std::min(dl - off, len));
  } else if (pci == 2 && active_) {  // consecutive frame
    take_bytes(f, 1, std::min(dl - 1, total_ - offset_));
    if (offset_ >= total_) complete(stamp);
  }
  // pci 3: flow control for the agent's own transfers to the server; not a path.
}

void PathTap::start(size_t total, size_t first_frame_bytes, size_t frame_bytes) {
  active_ = true;
  total_ = total;
  offset_ = 0;
  corrupted_now_ = false;
  ++counters_.messages_started;
  const size_t rest = total > first_frame_bytes ? total - first_frame_bytes : 0;
  counters_.frames_started += 1 + (rest + frame_bytes - 1) / std::max<size_t>(1, frame_bytes);
}

void PathTap::take_bytes(can::Frame& f, size_t from, size_t count) {
  for (size_t i = 0; i < count; ++i) {
    const size_t at = offset_ + i;
    if (at < kHeader) header_[at] = f.data[from + i];
  }
  // At most one changed byte per frame, never in the header, never in padding.
  if (corrupt_probability_ > 0 && rng_.chance(corrupt_probability_)) {
    const size_t first = offset_ < kHeader ? kHeader - offset_ : 0;  // frame-relative index of the first body byte
    if (first < count) {
      const size_t i = first + static_cast<size_t>(rng_.next() % (count - first));
      const uint8_t mask = static_cast<uint8_t>(1 + rng_.next() % 255);  // a burst within one byte
      f.data[from + i] ^= mask;
      corrupted_now_ = true;
      ++counters_.frames_corrupted;
    }
  }
  offset_ += count;
}

void PathTap::complete(TimeUs stamp) {
  active_ = false;
  if (total_ < kHeader || header_[0] != static_cast<uint8_t>(protocol::PayloadKind::kPath)) return;
  ++counters_.paths_seen;
  has_last_ = true;
  last_seq_ = read_u32(header_ + 8);
  last_stop_ = (header_[3] & protocol::kPathFinal) != 0 && read_u16(header_ + 6) == 0;
  last_time_us_ = stamp;
  if (corrupted_now_) {
    ++counters_.paths_corrupted;
    corrupted_seqs_.insert(last_seq_);
  }
}

}  // namespace muitare::sim
