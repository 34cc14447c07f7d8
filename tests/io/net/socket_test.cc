#include "io/net/socket.h"

#include <gtest/gtest.h>

#include "io/net/frame.h"

namespace roomex::io {
namespace {

const Endpoint kLoopback{"127.0.0.1", 0};

// A connected pair on loopback: `client` from Connect, `server` from Accept.
void Connect(TcpListener* listener, TcpConnection* client, TcpConnection* server) {
  *client = TcpConnection::Connect(Endpoint{"127.0.0.1", listener->port()}, 2000);
  ASSERT_EQ(listener->Accept(server, 2000), IoStatus::kOk);
}

// Reads until the peer closes, feeding a decoder; returns the frames and the end result.
FrameDecoder::Result ReadToEnd(TcpConnection* c, FrameDecoder* d, std::vector<Frame>* frames) {
  for (;;) {
    std::string bytes;
    const IoStatus s = c->Read(&bytes, 2000);
    if (s == IoStatus::kClosed) return d->Finish();
    if (s == IoStatus::kTimeout) {
      FrameDecoder::Result r;
      r.message = "timeout";
      r.error = FrameError::kPartialFrame;
      return r;
    }
    FrameDecoder::Result r = d->Feed(bytes);
    for (Frame& f : r.frames) frames->push_back(std::move(f));
    if (!r.ok()) return r;
  }
}

TEST(EndpointTest, ParsesHostAndPortAndRefusesTheRest) {
  const Endpoint e = ParseEndpoint("127.0.0.1:7878");
  EXPECT_EQ(e.host, "127.0.0.1");
  EXPECT_EQ(e.port, 7878);
  EXPECT_EQ(e.ToString(), "127.0.0.1:7878");
  for (const char* bad : {"127.0.0.1", ":80", "host:", "h:99999", "h:8x", "h:-1"}) {
    EXPECT_THROW(ParseEndpoint(bad), std::invalid_argument) << bad;
  }
}

TEST(TcpTest, FramesWrittenInSmallPiecesArriveWhole) {
  TcpListener listener(kLoopback);
  TcpConnection client, server;
  Connect(&listener, &client, &server);
  const std::string stream = EncodeFrame(MessageType::kHello, "feed 1.0") +
                             EncodeFrame(MessageType::kScan, std::string(100000, 's')) +
                             EncodeFrame(MessageType::kBye, "");
  for (std::size_t at = 0; at < stream.size(); at += 7777) {
    ASSERT_EQ(client.WriteAll(std::string_view(stream).substr(at, 7777), 2000), IoStatus::kOk);
  }
  client.ShutdownWrite();
  FrameDecoder d;
  std::vector<Frame> frames;
  const FrameDecoder::Result end = ReadToEnd(&server, &d, &frames);
  EXPECT_TRUE(end.ok()) << end.message;
  ASSERT_EQ(frames.size(), 3u);
  EXPECT_EQ(frames[0].payload, "feed 1.0");
  EXPECT_EQ(frames[1].payload.size(), 100000u);
  EXPECT_EQ(frames[2].type, MessageType::kBye);
}

TEST(TcpTest, PartialFrameThenDisconnectIsDiscardedAndTheDriverCanReconnect) {
  TcpListener listener(kLoopback);
  const std::string frame = EncodeFrame(MessageType::kScan, std::string(1000, 'p'));
  {
    TcpConnection client, server;
    Connect(&listener, &client, &server);
    ASSERT_EQ(client.WriteAll(EncodeFrame(MessageType::kHello, "x") + frame.substr(0, 300), 2000),
              IoStatus::kOk);
    client.Close();
    FrameDecoder d;
    std::vector<Frame> frames;
    const FrameDecoder::Result end = ReadToEnd(&server, &d, &frames);
    EXPECT_EQ(frames.size(), 1u);  // the hello before it is kept
    EXPECT_EQ(end.error, FrameError::kPartialFrame);
    EXPECT_NE(end.message.find("discarded partial frame (300 of 1016 bytes)"), std::string::npos)
        << end.message;
  }
  TcpConnection client, server;
  Connect(&listener, &client, &server);
  ASSERT_EQ(client.WriteAll(frame, 2000), IoStatus::kOk);
  client.Close();
  FrameDecoder d;
  std::vector<Frame> frames;
  EXPECT_TRUE(ReadToEnd(&server, &d, &frames).ok());
  EXPECT_EQ(frames.size(), 1u);
}

TEST(TcpTest, ReadTimesOutAndWriteReportsBackpressure) {
  TcpListener listener(kLoopback);
  TcpConnection client, server;
  Connect(&listener, &client, &server);
  std::string bytes;
  EXPECT_EQ(server.Read(&bytes, 50), IoStatus::kTimeout);
  EXPECT_TRUE(bytes.empty());
  // The server never reads: once the socket buffers are full the writer times out
  // instead of blocking forever or buffering without bound.
  const std::string chunk(1 << 20, 'b');
  IoStatus s = IoStatus::kOk;
  for (int i = 0; i < 256 && s == IoStatus::kOk; ++i) s = client.WriteAll(chunk, 100);
  EXPECT_EQ(s, IoStatus::kTimeout);
}

TEST(TcpTest, WritingToAClosedPeerSaysClosedWithoutSigpipe) {
  TcpListener listener(kLoopback);
  TcpConnection client, server;
  Connect(&listener, &client, &server);
  server.Close();
  IoStatus s = IoStatus::kOk;
  for (int i = 0; i < 100 && s == IoStatus::kOk; ++i)
    s = client.WriteAll(std::string(4096, 'x'), 500);
  EXPECT_EQ(s, IoStatus::kClosed);
  std::string bytes;
  EXPECT_EQ(client.Read(&bytes, 500), IoStatus::kClosed);
}

TEST(TcpTest, ConnectingToNoListenerIsAnErrorNamingTheAddress) {
  uint16_t port;
  {
    TcpListener gone(kLoopback);
    port = gone.port();
  }
  try {
    TcpConnection::Connect(Endpoint{"127.0.0.1", port}, 1000);
    FAIL() << "connected to a closed port";
  } catch (const SocketError& e) {
    EXPECT_NE(std::string(e.what()).find("127.0.0.1:" + std::to_string(port)), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(TcpConnection::Connect(Endpoint{"not-an-ip", 80}, 100), SocketError);
}

TEST(TcpTest, AcceptTimesOutWithoutAClient) {
  TcpListener listener(kLoopback);
  TcpConnection c;
  EXPECT_EQ(listener.Accept(&c, 20), IoStatus::kTimeout);
  EXPECT_FALSE(c.is_open());
}

TEST(UdpTest, DatagramsArriveWholeAndReceiveTimesOut) {
  UdpSocket rx = UdpSocket::Bind(kLoopback);
  UdpSocket tx = UdpSocket::ForSending();
  tx.SendTo(Endpoint{"127.0.0.1", rx.port()}, "one");
  tx.SendTo(Endpoint{"127.0.0.1", rx.port()}, std::string(1206, 'v'));
  std::string p;
  ASSERT_EQ(rx.Receive(&p, 1000), IoStatus::kOk);
  EXPECT_EQ(p, "one");
  ASSERT_EQ(rx.Receive(&p, 1000), IoStatus::kOk);
  EXPECT_EQ(p.size(), 1206u);
  EXPECT_EQ(rx.Receive(&p, 20), IoStatus::kTimeout);
}

}  // namespace
}  // namespace roomex::io
