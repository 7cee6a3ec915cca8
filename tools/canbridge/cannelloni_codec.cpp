#include "tools/canbridge/cannelloni_codec.hpp"

#include <cstring>

namespace muitare::canbridge {
namespace {

uint32_t read_be32(const uint8_t* p) {
  return (uint32_t{p[0]} << 24) | (uint32_t{p[1]} << 16) | (uint32_t{p[2]} << 8) | uint32_t{p[3]};
}
void write_be32(uint8_t* p, uint32_t v) {
  p[0] = static_cast<uint8_t>(v >> 24);
  p[1] = static_cast<uint8_t>(v >> 16);
  p[2] = static_cast<uint8_t>(v >> 8);
  p[3] = static_cast<uint8_t>(v);
}

// Parses one frame from `avail` bytes. kTruncatedFrame means "not enough bytes yet" (the TCP decoder
// reads on); any other error is final.
DecodeError parse_frame(const uint8_t* p, size_t avail, can::Frame& out, size_t& used) {
  if (avail < kFrameBaseSize) return DecodeError::kTruncatedFrame;
  out = can::Frame{};
  out.can_id = read_be32(p);
  const uint8_t len_byte = p[4];
  const bool fd = (len_byte & kFdLenFlag) != 0;
  const uint8_t len = len_byte & static_cast<uint8_t>(~kFdLenFlag);
  const bool rtr = (out.can_id & CAN_RTR_FLAG) != 0;
  if ((out.can_id & CAN_ERR_FLAG) != 0) return DecodeError::kBadIdentifier;
  if ((out.can_id & CAN_EFF_FLAG) == 0 && (out.can_id & CAN_EFF_MASK & ~CAN_SFF_MASK) != 0)
    return DecodeError::kBadIdentifier;
  if (fd ? (!can::valid_fd_len(len) || rtr) : len > CAN_MAX_DLEN) return DecodeError::kBadLength;
  size_t at = kFrameBaseSize;
  if (fd) {
    if (avail < at + 1) return DecodeError::kTruncatedFrame;
    out.flags = static_cast<uint8_t>((p[at] & (CANFD_BRS | CANFD_ESI)) | CANFD_FDF);
    ++at;
  }
  out.len = len;
  if (!rtr) {  // a remote frame carries its DLC in len but no data
    if (avail < at + len) return DecodeError::kTruncatedFrame;
    if (len > 0) std::memcpy(out.data, p + at, len);
    at += len;
  }
  used = at;
  return DecodeError::kNone;
}

}  // namespace

const char* to_string(DecodeError e) {
  switch (e) {
    case DecodeError::kNone: return "none";
    case DecodeError::kTruncatedHeader: return "truncated_header";
    case DecodeError::kWrongVersion: return "wrong_version";
    case DecodeError::kWrongOpCode: return "wrong_op_code";
    case DecodeError::kTruncatedFrame: return "truncated_frame";
    case DecodeError::kBadLength: return "bad_length";
    case DecodeError::kBadIdentifier: return "bad_identifier";
    case DecodeError::kTrailingBytes: return "trailing_bytes";
    case DecodeError::kTooManyFrames: return "too_many_frames";
    case DecodeError::kBadHello: return "bad_hello";
    case DecodeError::kCount_: break;
  }
  return "?";
}

size_t encoded_frame_size(const can::Frame& frame) {
  const bool rtr = (frame.can_id & CAN_RTR_FLAG) != 0;
  return kFrameBaseSize + (can::is_fd(frame) ? 1 : 0) + (rtr ? 0 : frame.len);
}

size_t encode_frame(const can::Frame& frame, uint8_t* out) {
  write_be32(out, frame.can_id);
  const bool fd = can::is_fd(frame);
  out[4] = static_cast<uint8_t>(frame.len | (fd ? kFdLenFlag : 0));
  size_t at = kFrameBaseSize;
  if (fd) out[at++] = frame.flags;
  if ((frame.can_id & CAN_RTR_FLAG) == 0 && frame.len > 0) {
    std::memcpy(out + at, frame.data, frame.len);
    at += frame.len;
  }
  return at;
}

void DatagramBuilder::reset(uint8_t sequence) {
  buffer_[0] = kCannelloniVersion;
  buffer_[1] = kOpData;
  buffer_[2] = sequence;
  buffer_[3] = 0;
  buffer_[4] = 0;
  size_ = kHeaderSize;
  count_ = 0;
}

bool DatagramBuilder::add(const can::Frame& frame) {
  if (!fits(frame) || count_ == UINT16_MAX) return false;
  size_ += encode_frame(frame, buffer_ + size_);
  ++count_;
  buffer_[3] = static_cast<uint8_t>(count_ >> 8);
  buffer_[4] = static_cast<uint8_t>(count_);
  return true;
}

DatagramResult decode_datagram(const uint8_t* bytes, size_t size, can::Frame* out, size_t out_capacity) {
  DatagramResult r;
  if (size < kHeaderSize) {
    r.error = DecodeError::kTruncatedHeader;
    return r;
  }
  if (bytes[0] != kCannelloniVersion) {
    r.error = DecodeError::kWrongVersion;
    return r;
  }
  if (bytes[1] != kOpData) {
    r.error = DecodeError::kWrongOpCode;
    return r;
  }
  r.sequence = bytes[2];
  const uint16_t count = static_cast<uint16_t>((bytes[3] << 8) | bytes[4]);
  if (count > out_capacity) {
    // Each frame takes at least 5 bytes: a count the datagram cannot hold is a truncation, not a
    // capacity problem of ours.
    r.error = (size - kHeaderSize) / kFrameBaseSize < count ? DecodeError::kTruncatedFrame : DecodeError::kTooManyFrames;
    return r;
  }
  size_t at = kHeaderSize;
  for (uint16_t i = 0; i < count; ++i) {
    size_t used = 0;
    const DecodeError e = parse_frame(bytes + at, size - at, out[i], used);
    if (e != DecodeError::kNone) {
      r.error = e;
      return r;
    }
    at += used;
  }
  if (at != size) {
    r.error = DecodeError::kTrailingBytes;
    return r;
  }
  r.count = count;
  return r;
}

void TcpStreamDecoder::reset() {
  hello_done_ = false;
  error_ = DecodeError::kNone;
  have_ = 0;
  need_ = kFrameBaseSize;
}

TcpStreamDecoder::Feed TcpStreamDecoder::feed(const uint8_t* data, size_t size, size_t& consumed, can::Frame& out) {
  consumed = 0;
  if (error_ != DecodeError::kNone) return Feed::kError;
  while (consumed < size) {
    if (!hello_done_) {
      const uint8_t b = data[consumed++];
      if (b != static_cast<uint8_t>(kTcpHello[have_])) {
        error_ = DecodeError::kBadHello;
        return Feed::kError;
      }
      if (++have_ == kTcpHelloSize) {
        hello_done_ = true;
        have_ = 0;
      }
      continue;
    }
    // Copy up to what the current frame needs: first its 5-byte base, then (once the base says how
    // long it is) the rest; a frame is at most 70 bytes.
    const size_t want = need_ - have_;
    const size_t take = want < size - consumed ? want : size - consumed;
    std::memcpy(buffer_ + have_, data + consumed, take);
    have_ += take;
    consumed += take;
    if (have_ < need_) break;
    size_t used = 0;
    const DecodeError e = parse_frame(buffer_, have_, out, used);
    if (e == DecodeError::kNone) {
      have_ = 0;
      need_ = kFrameBaseSize;
      return Feed::kFrame;
    }
    if (e != DecodeError::kTruncatedFrame || have_ > kFrameBaseSize) {
      error_ = e;
      return Feed::kError;
    }
    // The base is valid and announces a longer frame.
    const bool fd = (buffer_[4] & kFdLenFlag) != 0;
    const bool rtr = (buffer_[0] & 0x40) != 0;  // CAN_RTR_FLAG in the big-endian can_id
    need_ = kFrameBaseSize + (fd ? 1 : 0) + (rtr ? 0 : (buffer_[4] & static_cast<uint8_t>(~kFdLenFlag)));
  }
  return Feed::kNeedMore;
}

}  // namespace muitare::canbridge
