#include "io/net/frame.h"

#include <gtest/gtest.h>

#include <random>

namespace roomex::io {
namespace {

std::string Payload(std::size_t n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::string s(n, '\0');
  for (char& c : s) c = static_cast<char>(rng() & 0xFF);
  return s;
}

// The header bytes of a frame announcing `length` payload bytes, with a valid CRC of the
// header alone (the payload never comes).
std::string HeaderOnly(MessageType type, uint32_t length) {
  std::string h(kFrameMagic, 4);
  h.push_back(static_cast<char>(kFrameVersion));
  h.push_back(static_cast<char>(type));
  AppendLe16(0, &h);
  AppendLe32(length, &h);
  AppendLe32(Crc32(h), &h);
  return h;
}

TEST(Crc32Test, MatchesTheStandardCheckValue) {
  EXPECT_EQ(Crc32("123456789"), 0xCBF43926u);
  EXPECT_EQ(Crc32(""), 0u);
  EXPECT_EQ(Crc32("The quick brown fox jumps over the lazy dog"), 0x414FA339u);
}

TEST(Crc32Test, ContinuesAcrossPieces) {
  const std::string data = Payload(1000, 1);
  EXPECT_EQ(Crc32(data.substr(300), Crc32(data.substr(0, 300))), Crc32(data));
}

TEST(FrameTest, HeaderLayoutIsLittleEndianWithMagicAndCrc) {
  const std::string f = EncodeFrame(MessageType::kScan, "abc");
  ASSERT_EQ(f.size(), kFrameHeaderBytes + 3);
  EXPECT_EQ(f.substr(0, 4), "RMX1");
  EXPECT_EQ(static_cast<uint8_t>(f[4]), kFrameVersion);
  EXPECT_EQ(static_cast<uint8_t>(f[5]), 2);  // scan
  EXPECT_EQ(LoadLe16(f.data() + 6), 0);
  EXPECT_EQ(LoadLe32(f.data() + 8), 3u);
  EXPECT_EQ(LoadLe32(f.data() + 12), Crc32("abc", Crc32(std::string_view(f.data(), 12))));
  EXPECT_EQ(f.substr(16), "abc");
}

TEST(FrameDecoderTest, RoundTripsEveryMessageTypeInOneFeed) {
  std::string stream;
  std::vector<Frame> sent;
  for (uint8_t t = 1; t <= 7; ++t) {
    Frame f;
    f.type = static_cast<MessageType>(t);
    f.payload = Payload(t * 37, t);
    sent.push_back(f);
    stream += EncodeFrame(f);
  }
  FrameDecoder d;
  const FrameDecoder::Result r = d.Feed(stream);
  ASSERT_TRUE(r.ok()) << r.message;
  ASSERT_EQ(r.frames.size(), sent.size());
  for (std::size_t i = 0; i < sent.size(); ++i) {
    EXPECT_EQ(r.frames[i].type, sent[i].type);
    EXPECT_EQ(r.frames[i].payload, sent[i].payload);
  }
  EXPECT_EQ(d.buffered_bytes(), 0u);
  EXPECT_EQ(d.stream_offset(), stream.size());
  EXPECT_TRUE(d.Finish().ok());
}

TEST(FrameDecoderTest, ReassemblesFramesSplitAtEveryPossibleByte) {
  const std::string a = EncodeFrame(MessageType::kScan, Payload(50, 2));
  const std::string b = EncodeFrame(MessageType::kHeartbeat, "");
  const std::string stream = a + b;
  for (std::size_t cut = 0; cut <= stream.size(); ++cut) {
    FrameDecoder d;
    FrameDecoder::Result r1 = d.Feed(std::string_view(stream).substr(0, cut));
    FrameDecoder::Result r2 = d.Feed(std::string_view(stream).substr(cut));
    ASSERT_TRUE(r1.ok() && r2.ok()) << "cut " << cut;
    std::vector<Frame> all = r1.frames;
    all.insert(all.end(), r2.frames.begin(), r2.frames.end());
    ASSERT_EQ(all.size(), 2u) << "cut " << cut;
    EXPECT_EQ(all[0].payload, Payload(50, 2));
    EXPECT_EQ(all[1].type, MessageType::kHeartbeat);
    EXPECT_EQ(r1.frames.size(), (cut >= a.size() ? 1u : 0u) + (cut == stream.size() ? 1u : 0u))
        << "cut " << cut;
  }
}

TEST(FrameDecoderTest, ByteAtATimeGivesTheSameFrames) {
  const std::string stream =
      EncodeFrame(MessageType::kDecision, "{\"scan\":1}") + EncodeFrame(MessageType::kBye, "");
  FrameDecoder d;
  std::vector<Frame> got;
  for (const char c : stream) {
    FrameDecoder::Result r = d.Feed(std::string_view(&c, 1));
    ASSERT_TRUE(r.ok());
    for (Frame& f : r.frames) got.push_back(std::move(f));
  }
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0].payload, "{\"scan\":1}");
  EXPECT_EQ(got[1].type, MessageType::kBye);
}

TEST(FrameDecoderTest, RefusesA4GigabyteLengthFromTheHeaderAlone) {
  FrameDecoder d;
  const FrameDecoder::Result r = d.Feed(HeaderOnly(MessageType::kScan, 0xFFFFFFFFu));
  EXPECT_EQ(r.error, FrameError::kTooLarge);
  EXPECT_NE(r.message.find("4294967295 bytes exceeds the maximum of 67108864"), std::string::npos)
      << r.message;
  // Nothing of the announced payload is held.
  EXPECT_EQ(d.buffered_bytes(), 0u);
}

TEST(FrameDecoderTest, MaximumIsAnOption) {
  FrameDecoderOptions o;
  o.max_payload_bytes = 10;
  FrameDecoder d(o);
  EXPECT_TRUE(d.Feed(EncodeFrame(MessageType::kHello, std::string(10, 'x'))).ok());
  EXPECT_EQ(d.Feed(EncodeFrame(MessageType::kHello, std::string(11, 'x'))).error,
            FrameError::kTooLarge);
  o.max_payload_bytes = 0;
  EXPECT_THROW(o.Validate(), std::invalid_argument);
}

TEST(FrameDecoderTest, EachKindOfBadHeaderHasItsOwnError) {
  const std::string good = EncodeFrame(MessageType::kScan, "payload");
  struct Case {
    std::size_t at;
    char value;
    FrameError error;
    const char* text;
  };
  const Case cases[] = {
      {0, 'X', FrameError::kBadMagic, "bad magic"},
      {4, 9, FrameError::kUnsupportedVersion, "unsupported protocol version 9"},
      {5, 42, FrameError::kUnknownType, "unknown message type 42"},
      {5, 0, FrameError::kUnknownType, "unknown message type 0"},
      {6, 1, FrameError::kUnknownFlags, "unknown flags 1"},
      {12, 0x55, FrameError::kBadCrc, "CRC mismatch"},
      {20, 'Z', FrameError::kBadCrc, "CRC mismatch in a scan frame"},
  };
  for (const Case& c : cases) {
    std::string bad = good;
    bad[c.at] = c.value;
    FrameDecoder d;
    const FrameDecoder::Result r = d.Feed(bad);
    EXPECT_EQ(r.error, c.error) << "byte " << c.at << ": " << r.message;
    EXPECT_NE(r.message.find(c.text), std::string::npos) << r.message;
    EXPECT_TRUE(r.frames.empty());
  }
}

TEST(FrameDecoderTest, BadMagicIsSeenBeforeTheHeaderIsComplete) {
  FrameDecoder d;
  EXPECT_TRUE(d.Feed("RM").ok());
  EXPECT_EQ(d.Feed("Q").error, FrameError::kBadMagic);
}

TEST(FrameDecoderTest, StaysFailedAfterAnErrorButKeepsEarlierFrames) {
  std::string bad = EncodeFrame(MessageType::kScan, "two");
  bad.back() ^= 1;
  FrameDecoder d;
  const FrameDecoder::Result r = d.Feed(EncodeFrame(MessageType::kScan, "one") + bad);
  ASSERT_EQ(r.frames.size(), 1u);
  EXPECT_EQ(r.frames[0].payload, "one");
  EXPECT_EQ(r.error, FrameError::kBadCrc);
  EXPECT_EQ(r.offset, kFrameHeaderBytes + 3);  // where the damaged frame starts
  EXPECT_EQ(d.Feed(EncodeFrame(MessageType::kBye, "")).error, FrameError::kBadCrc);
}

TEST(FrameDecoderTest, PartialFrameThenEndIsDiscardedWithItsSize) {
  const std::string f = EncodeFrame(MessageType::kScan, Payload(100, 3));
  FrameDecoder d;
  ASSERT_TRUE(d.Feed(std::string_view(f).substr(0, 40)).ok());
  EXPECT_EQ(d.buffered_bytes(), 40u);
  const FrameDecoder::Result end = d.Finish();
  EXPECT_EQ(end.error, FrameError::kPartialFrame);
  EXPECT_NE(end.message.find("discarded partial frame (40 of 116 bytes)"), std::string::npos)
      << end.message;
  // The decoder takes a new stream (a reconnect) afterwards.
  const FrameDecoder::Result again = d.Feed(f);
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(again.frames.size(), 1u);
}

TEST(FrameDecoderTest, PartialHeaderThenEndNamesTheHeader) {
  FrameDecoder d;
  ASSERT_TRUE(d.Feed("RMX1\x01").ok());
  const FrameDecoder::Result end = d.Finish();
  EXPECT_EQ(end.error, FrameError::kPartialFrame);
  EXPECT_NE(end.message.find("(5 of 16 header bytes)"), std::string::npos) << end.message;
}

TEST(FrameDecoderTest, RandomGarbageNeverCrashesAndIsRefused) {
  std::mt19937 rng(7);
  for (int i = 0; i < 200; ++i) {
    const std::string junk = Payload(1 + rng() % 300, static_cast<uint32_t>(i));
    FrameDecoder d;
    const FrameDecoder::Result r = d.Feed(junk);
    // Random bytes start with "RMX1" with negligible probability.
    EXPECT_EQ(r.error, FrameError::kBadMagic);
  }
}

}  // namespace
}  // namespace roomex::io
