// libFuzzer target for the frame decoder of the online protocol (io/frame.h). The input
// is a byte stream as a peer might send it. Whatever it holds, the decoder must end in
// frames or a FrameError, never in a crash, an out-of-bounds access, or holding more
// than one frame's worth of bytes. The first input byte chooses how the stream is cut
// into reads, so that partial frames across reads are exercised; the same stream fed
// whole must give the same frames and the same error.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>
#include <vector>

#include "io/net/frame.h"

namespace {

using roomex::io::Frame;
using roomex::io::FrameDecoder;
using roomex::io::FrameDecoderOptions;
using roomex::io::FrameError;

struct Outcome {
  std::vector<Frame> frames;
  FrameError error = FrameError::kOk;
};

// A small maximum, so that "too large" is reachable and the buffer bound is checkable.
constexpr uint32_t kMaxPayload = 4096;

Outcome Decode(std::string_view stream, std::size_t piece) {
  FrameDecoderOptions options;
  options.max_payload_bytes = kMaxPayload;
  FrameDecoder decoder(options);
  Outcome out;
  while (!stream.empty() && out.error == FrameError::kOk) {
    const std::string_view part = stream.substr(0, piece);
    stream.remove_prefix(part.size());
    FrameDecoder::Result r = decoder.Feed(part);
    if (decoder.buffered_bytes() > roomex::io::kFrameHeaderBytes + kMaxPayload) std::abort();
    for (Frame& f : r.frames) {
      if (f.payload.size() > kMaxPayload) std::abort();
      out.frames.push_back(std::move(f));
    }
    out.error = r.error;
  }
  if (out.error == FrameError::kOk) out.error = decoder.Finish().error;
  return out;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::size_t piece = 1 + data[0] % 64;
  const std::string_view stream(reinterpret_cast<const char*>(data + 1), size - 1);
  const Outcome pieces = Decode(stream, piece);
  const Outcome whole = Decode(stream, stream.size() + 1);
  if (pieces.error != whole.error || pieces.frames.size() != whole.frames.size()) std::abort();
  for (std::size_t i = 0; i < whole.frames.size(); ++i) {
    if (pieces.frames[i].payload != whole.frames[i].payload ||
        pieces.frames[i].type != whole.frames[i].type) {
      std::abort();
    }
    // Every decoded frame encodes back to bytes that decode to itself.
    const Outcome again = Decode(roomex::io::EncodeFrame(whole.frames[i]), 7);
    if (again.error != FrameError::kOk || again.frames.size() != 1 ||
        again.frames[0].payload != whole.frames[i].payload) {
      std::abort();
    }
  }
  return 0;
}
