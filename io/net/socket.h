// Small POSIX TCP and UDP sockets for the online protocol and the Velodyne receiver.
// IPv4 only. Every wait is bounded by a timeout (poll), nothing raises SIGPIPE, and
// errors are SocketError exceptions naming the address and the call.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>

namespace roomex::io {

class SocketError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// What a bounded wait ended with.
enum class IoStatus {
  kOk,       // done (data read, everything written, a client accepted, a datagram received)
  kTimeout,  // nothing happened within the timeout
  kClosed,   // the peer closed the connection (TCP) or reset it
};
const char* ToString(IoStatus s);

struct Endpoint {
  std::string host = "127.0.0.1";  // dotted IPv4 or "localhost"
  uint16_t port = 0;
  std::string ToString() const { return host + ":" + std::to_string(port); }
};
// Parses "HOST:PORT"; throws std::invalid_argument naming the text.
Endpoint ParseEndpoint(const std::string& text);

// An owned file descriptor; closes on destruction. Movable, not copyable.
class SocketFd {
 public:
  SocketFd() = default;
  explicit SocketFd(int fd) : fd_(fd) {}
  ~SocketFd() { Reset(); }
  SocketFd(SocketFd&& o) noexcept : fd_(o.Release()) {}
  SocketFd& operator=(SocketFd&& o) noexcept;
  SocketFd(const SocketFd&) = delete;
  SocketFd& operator=(const SocketFd&) = delete;
  int get() const { return fd_; }
  bool valid() const { return fd_ >= 0; }
  int Release();
  void Reset();

 private:
  int fd_ = -1;
};

class TcpConnection {
 public:
  TcpConnection() = default;
  TcpConnection(SocketFd fd, std::string peer) : fd_(std::move(fd)), peer_(std::move(peer)) {}
  // Connects within `timeout_ms`; throws SocketError naming the endpoint on refusal/timeout.
  static TcpConnection Connect(const Endpoint& to, int timeout_ms);

  // Waits up to `timeout_ms` for data and appends what is there (at most `max_bytes`)
  // to `out`: kOk, kTimeout, or kClosed at the end of the stream.
  IoStatus Read(std::string* out, int timeout_ms, std::size_t max_bytes = 65536);
  // Writes all of `bytes`. kTimeout when the peer takes nothing for `timeout_ms` (it is
  // not reading: backpressure); kClosed when it has gone.
  IoStatus WriteAll(std::string_view bytes, int timeout_ms);
  void ShutdownWrite();  // half-close: the peer reads end-of-stream
  void Close() { fd_.Reset(); }
  bool is_open() const { return fd_.valid(); }
  const std::string& peer() const { return peer_; }

 private:
  SocketFd fd_;
  std::string peer_;
};

class TcpListener {
 public:
  // Listens on `at` (port 0: the system picks one, see port()). Throws SocketError.
  explicit TcpListener(const Endpoint& at, int backlog = 4);
  uint16_t port() const { return port_; }
  // Waits up to `timeout_ms` for a client: kOk with `out` connected, or kTimeout.
  IoStatus Accept(TcpConnection* out, int timeout_ms);

 private:
  SocketFd fd_;
  uint16_t port_ = 0;
};

class UdpSocket {
 public:
  // Bound to `at` for receiving (port 0: the system picks one); asks for a receive buffer
  // of `receive_buffer_bytes` so that bursts (a Velodyne sends ~750 packets/s) are not
  // dropped. Throws SocketError.
  static UdpSocket Bind(const Endpoint& at, int receive_buffer_bytes = 4 << 20);
  // Unbound, for sending.
  static UdpSocket ForSending();

  // Waits up to `timeout_ms` for one datagram and puts it in `payload`: kOk or kTimeout.
  IoStatus Receive(std::string* payload, int timeout_ms);
  void SendTo(const Endpoint& to, std::string_view payload);  // throws SocketError
  uint16_t port() const { return port_; }

 private:
  SocketFd fd_;
  uint16_t port_ = 0;
};

}  // namespace roomex::io
