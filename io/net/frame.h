// The framing of roomex's online protocol (`roomex serve` / `roomex feed`) and of the scan
// journal. C++ standard library only, so that a fuzzer build compiles frame.cc alone.
//
// One message is a 16-byte header followed by the payload:
//
//   offset size  field
//        0    4  magic "RMX1"
//        4    1  version (kFrameVersion)
//        5    1  type (MessageType)
//        6    2  flags, u16 little-endian (no flag is defined yet: must be 0)
//        8    4  payload length in bytes, u32 little-endian
//       12    4  CRC-32 (IEEE 802.3) of header bytes 0..11 followed by the payload, u32 LE
//       16    n  payload
//
// A receiver checks magic, version, type, flags and the length against its maximum as
// soon as the header is in, before it keeps any payload bytes; a peer that announces
// 4 GB is refused after 16 bytes. Every refusal has its own FrameError code.
#pragma once

#include "io/formats/bytes.h"

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace roomex::io {

// CRC-32 (IEEE 802.3, reflected polynomial 0xEDB88320, the one of zlib and Ethernet).
// `crc` continues an earlier call: Crc32(b, Crc32(a)) == Crc32(a + b).
// Crc32("123456789") == 0xCBF43926.
uint32_t Crc32(std::string_view bytes, uint32_t crc = 0);

inline constexpr char kFrameMagic[4] = {'R', 'M', 'X', '1'};
inline constexpr uint8_t kFrameVersion = 1;
inline constexpr std::size_t kFrameHeaderBytes = 16;
inline constexpr uint32_t kDefaultMaxPayloadBytes = 64u << 20;  // 64 MiB

enum class MessageType : uint8_t {
  kHello = 1,      // either way: who is speaking (client: UTF-8 text; server: JSON status)
  kScan = 2,       // client -> server: one scan (io/messages.h)
  kAck = 3,        // server -> client: a scan is journaled (or refused, with the reason)
  kDecision = 4,   // server -> client: where to go next (io/messages.h)
  kError = 5,      // either way: a message the sender could not take, or why it closes
                   // the connection (UTF-8 text)
  kHeartbeat = 6,  // either way: still alive, empty payload
  kBye = 7,        // either way: orderly end of the session, empty payload
  kPose = 8,       // client -> server: where the robot stands for the next Velodyne scan
};
const char* ToString(MessageType t);
// True for the values of MessageType above.
bool IsKnownMessageType(uint8_t value);

struct Frame {
  MessageType type = MessageType::kHeartbeat;
  uint16_t flags = 0;
  std::string payload;  // raw bytes
};

// The header and payload of `frame`, ready to send. Throws std::invalid_argument when the
// payload does not fit the 32-bit length field.
std::string EncodeFrame(const Frame& frame);
std::string EncodeFrame(MessageType type, std::string_view payload);

enum class FrameError {
  kOk,
  kBadMagic,            // the first 4 bytes are not "RMX1": not a roomex peer or desynchronised
  kUnsupportedVersion,  // a version this build does not speak
  kUnknownType,         // a type byte outside MessageType
  kUnknownFlags,        // a flag bit this version does not define
  kTooLarge,            // the announced payload exceeds the receiver's maximum
  kBadCrc,              // header or payload damaged in transit
  kPartialFrame,        // the stream ended inside a frame
};
const char* ToString(FrameError e);

struct FrameDecoderOptions {
  uint32_t max_payload_bytes = kDefaultMaxPayloadBytes;  // bytes; larger frames are refused
  void Validate() const;  // throws std::invalid_argument naming the field
};

// Incremental decoder for a byte stream: bytes go in as they arrive, in pieces of any
// size, and complete frames come out. After an error the stream cannot be trusted (the
// frame boundaries are lost): the decoder stays failed and the connection should close.
class FrameDecoder {
 public:
  struct Result {
    std::vector<Frame> frames;  // complete frames, in order (also those before an error)
    FrameError error = FrameError::kOk;
    std::string message;  // human-readable, empty when error == kOk
    uint64_t offset = 0;  // on error: stream offset of the failing frame's start
    bool ok() const { return error == FrameError::kOk; }
  };

  explicit FrameDecoder(const FrameDecoderOptions& options = {});

  // Takes the next bytes of the stream. The result holds every frame they complete; when
  // they end inside a frame the rest is kept for the next call (need more).
  Result Feed(std::string_view bytes);
  // The stream has ended. kOk when it ended on a frame boundary; kPartialFrame,
  // "discarded partial frame (N of M bytes)", when it ended inside one (the bytes are
  // dropped); an earlier error again if there was one. Then the decoder is reset and can
  // take a new stream (a reconnect).
  Result Finish();

  // Bytes of an incomplete frame held for the next Feed.
  std::size_t buffered_bytes() const { return buffer_.size(); }
  // Offset in the stream of the next frame's first byte (bytes consumed by complete frames).
  uint64_t stream_offset() const { return consumed_; }
  FrameError error() const { return error_; }

 private:
  // Records the error; every later call returns it again.
  void Fail(FrameError e, std::string message, Result* result);
  // Checks the complete header in buffer_; returns the whole frame's size or 0 on error.
  std::size_t CheckHeader(Result* result);

  FrameDecoderOptions options_;
  std::string buffer_;           // the frame being received: at most one frame's bytes
  std::size_t frame_bytes_ = 0;  // its total size once its header is in, else 0
  uint64_t consumed_ = 0;
  FrameError error_ = FrameError::kOk;
  std::string error_message_;
};

}  // namespace roomex::io
