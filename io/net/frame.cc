#include "io/net/frame.h"

#include <algorithm>
#include <array>
#include <cstring>
#include <stdexcept>
#include <utility>

namespace roomex::io {
namespace {

std::array<uint32_t, 256> MakeCrcTable() {
  std::array<uint32_t, 256> table{};
  for (uint32_t i = 0; i < 256; ++i) {
    uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1u) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    table[i] = c;
  }
  return table;
}

// Header field offsets (see frame.h).
constexpr std::size_t kVersionAt = 4;
constexpr std::size_t kTypeAt = 5;
constexpr std::size_t kFlagsAt = 6;
constexpr std::size_t kLengthAt = 8;
constexpr std::size_t kCrcAt = 12;
constexpr uint16_t kKnownFlags = 0;

}  // namespace

uint32_t Crc32(std::string_view bytes, uint32_t crc) {
  static const std::array<uint32_t, 256> table = MakeCrcTable();
  uint32_t c = ~crc;
  for (const char ch : bytes) c = table[(c ^ static_cast<uint8_t>(ch)) & 0xFFu] ^ (c >> 8);
  return ~c;
}

const char* ToString(MessageType t) {
  switch (t) {
    case MessageType::kHello:
      return "hello";
    case MessageType::kScan:
      return "scan";
    case MessageType::kAck:
      return "ack";
    case MessageType::kDecision:
      return "decision";
    case MessageType::kError:
      return "error";
    case MessageType::kHeartbeat:
      return "heartbeat";
    case MessageType::kBye:
      return "bye";
    case MessageType::kPose:
      return "pose";
  }
  return "unknown";
}

bool IsKnownMessageType(uint8_t value) {
  return value >= static_cast<uint8_t>(MessageType::kHello) &&
         value <= static_cast<uint8_t>(MessageType::kPose);
}

const char* ToString(FrameError e) {
  switch (e) {
    case FrameError::kOk:
      return "ok";
    case FrameError::kBadMagic:
      return "bad_magic";
    case FrameError::kUnsupportedVersion:
      return "unsupported_version";
    case FrameError::kUnknownType:
      return "unknown_type";
    case FrameError::kUnknownFlags:
      return "unknown_flags";
    case FrameError::kTooLarge:
      return "too_large";
    case FrameError::kBadCrc:
      return "bad_crc";
    case FrameError::kPartialFrame:
      return "partial_frame";
  }
  return "unknown";
}

std::string EncodeFrame(const Frame& frame) {
  if (frame.payload.size() > 0xFFFFFFFFull) {
    throw std::invalid_argument("EncodeFrame: payload of " + std::to_string(frame.payload.size()) +
                                " bytes does not fit the 32-bit length field");
  }
  std::string out;
  out.reserve(kFrameHeaderBytes + frame.payload.size());
  out.append(kFrameMagic, sizeof(kFrameMagic));
  out.push_back(static_cast<char>(kFrameVersion));
  out.push_back(static_cast<char>(frame.type));
  AppendLe16(frame.flags, &out);
  AppendLe32(static_cast<uint32_t>(frame.payload.size()), &out);
  const uint32_t crc = Crc32(frame.payload, Crc32(out));
  AppendLe32(crc, &out);
  out += frame.payload;
  return out;
}

std::string EncodeFrame(MessageType type, std::string_view payload) {
  Frame f;
  f.type = type;
  f.payload = std::string(payload);
  return EncodeFrame(f);
}

void FrameDecoderOptions::Validate() const {
  if (max_payload_bytes == 0) {
    throw std::invalid_argument("FrameDecoderOptions.max_payload_bytes must be > 0");
  }
}

FrameDecoder::FrameDecoder(const FrameDecoderOptions& options) : options_(options) {
  options_.Validate();
}

void FrameDecoder::Fail(FrameError e, std::string message, Result* result) {
  error_ = e;
  error_message_ = std::move(message);
  result->error = e;
  result->message = error_message_;
  result->offset = consumed_;
  buffer_.clear();
  buffer_.shrink_to_fit();
  frame_bytes_ = 0;
}

std::size_t FrameDecoder::CheckHeader(Result* result) {
  const char* h = buffer_.data();
  const uint8_t version = static_cast<uint8_t>(h[kVersionAt]);
  const uint8_t type = static_cast<uint8_t>(h[kTypeAt]);
  const uint16_t flags = LoadLe16(h + kFlagsAt);
  const uint32_t length = LoadLe32(h + kLengthAt);
  if (version != kFrameVersion) {
    Fail(FrameError::kUnsupportedVersion,
         "unsupported protocol version " + std::to_string(version) + " (this build speaks " +
             std::to_string(kFrameVersion) + ")",
         result);
    return 0;
  }
  if (!IsKnownMessageType(type)) {
    Fail(FrameError::kUnknownType, "unknown message type " + std::to_string(type), result);
    return 0;
  }
  if ((flags & ~kKnownFlags) != 0) {
    Fail(FrameError::kUnknownFlags, "unknown flags " + std::to_string(flags), result);
    return 0;
  }
  if (length > options_.max_payload_bytes) {
    Fail(FrameError::kTooLarge,
         std::string(ToString(static_cast<MessageType>(type))) + " payload of " +
             std::to_string(length) + " bytes exceeds the maximum of " +
             std::to_string(options_.max_payload_bytes) + " bytes",
         result);
    return 0;
  }
  return kFrameHeaderBytes + length;
}

FrameDecoder::Result FrameDecoder::Feed(std::string_view bytes) {
  Result result;
  if (error_ != FrameError::kOk) {
    result.error = error_;
    result.message = error_message_;
    result.offset = consumed_;
    return result;
  }
  for (;;) {
    if (frame_bytes_ == 0) {
      // Header: take only what completes it, check the magic as its bytes arrive.
      const std::size_t take = std::min(kFrameHeaderBytes - buffer_.size(), bytes.size());
      buffer_.append(bytes.data(), take);
      bytes.remove_prefix(take);
      const std::size_t magic_have = std::min(buffer_.size(), sizeof(kFrameMagic));
      if (std::memcmp(buffer_.data(), kFrameMagic, magic_have) != 0) {
        Fail(FrameError::kBadMagic, "bad magic (expected \"RMX1\")", &result);
        return result;
      }
      if (buffer_.size() < kFrameHeaderBytes) return result;  // need more
      frame_bytes_ = CheckHeader(&result);
      if (frame_bytes_ == 0) return result;
    }
    // Payload: only up to the end of this frame.
    const std::size_t take = std::min(frame_bytes_ - buffer_.size(), bytes.size());
    buffer_.append(bytes.data(), take);
    bytes.remove_prefix(take);
    if (buffer_.size() < frame_bytes_) return result;  // need more

    const std::string_view all(buffer_);
    const uint32_t stored = LoadLe32(buffer_.data() + kCrcAt);
    const uint32_t computed = Crc32(all.substr(kFrameHeaderBytes), Crc32(all.substr(0, kCrcAt)));
    if (stored != computed) {
      Fail(FrameError::kBadCrc,
           "CRC mismatch in a " +
               std::string(ToString(static_cast<MessageType>(buffer_[kTypeAt]))) + " frame of " +
               std::to_string(frame_bytes_ - kFrameHeaderBytes) + " payload bytes",
           &result);
      return result;
    }
    Frame frame;
    frame.type = static_cast<MessageType>(buffer_[kTypeAt]);
    frame.flags = LoadLe16(buffer_.data() + kFlagsAt);
    frame.payload = std::move(buffer_);
    frame.payload.erase(0, kFrameHeaderBytes);
    result.frames.push_back(std::move(frame));
    consumed_ += frame_bytes_;
    buffer_.clear();
    frame_bytes_ = 0;
    if (bytes.empty()) return result;
  }
}

FrameDecoder::Result FrameDecoder::Finish() {
  Result result;
  if (error_ != FrameError::kOk) {
    result.error = error_;
    result.message = error_message_;
    result.offset = consumed_;
  } else if (!buffer_.empty()) {
    const std::string detail =
        frame_bytes_ == 0
            ? std::to_string(buffer_.size()) + " of " + std::to_string(kFrameHeaderBytes) +
                  " header bytes"
            : std::to_string(buffer_.size()) + " of " + std::to_string(frame_bytes_) + " bytes";
    Fail(FrameError::kPartialFrame, "discarded partial frame (" + detail + ")", &result);
  }
  // Ready for a new stream.
  buffer_.clear();
  frame_bytes_ = 0;
  consumed_ = 0;
  error_ = FrameError::kOk;
  error_message_.clear();
  return result;
}

}  // namespace roomex::io
