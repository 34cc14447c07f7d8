#include "io/net/socket.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>

namespace roomex::io {
namespace {

std::string Errno() { return std::strerror(errno); }

sockaddr_in ToSockaddr(const Endpoint& e) {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(e.port);
  const std::string host = e.host == "localhost" ? "127.0.0.1" : e.host;
  if (::inet_pton(AF_INET, host.c_str(), &a.sin_addr) != 1) {
    throw SocketError(e.ToString() + ": not an IPv4 address");
  }
  return a;
}

std::string ToString(const sockaddr_in& a) {
  char buf[INET_ADDRSTRLEN] = {};
  ::inet_ntop(AF_INET, &a.sin_addr, buf, sizeof buf);
  return std::string(buf) + ":" + std::to_string(ntohs(a.sin_port));
}

uint16_t BoundPort(int fd) {
  sockaddr_in a{};
  socklen_t len = sizeof a;
  if (::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len) != 0) return 0;
  return ntohs(a.sin_port);
}

SocketFd NewSocket(int type, const std::string& what) {
  SocketFd fd(::socket(AF_INET, type | SOCK_CLOEXEC, 0));
  if (!fd.valid()) throw SocketError(what + ": socket(): " + Errno());
  return fd;
}

// poll() on one descriptor; retries EINTR with the remaining time. True when ready.
bool WaitFor(int fd, short events, int timeout_ms, short* revents = nullptr) {
  using Clock = std::chrono::steady_clock;
  const auto deadline = Clock::now() + std::chrono::milliseconds(timeout_ms);
  for (;;) {
    pollfd p{fd, events, 0};
    const int left =
        timeout_ms < 0
            ? -1
            : static_cast<int>(std::max<int64_t>(
                  0, std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now())
                         .count()));
    const int rc = ::poll(&p, 1, left);
    if (rc < 0 && errno == EINTR) continue;
    if (rc < 0) throw SocketError(std::string("poll(): ") + Errno());
    if (revents) *revents = p.revents;
    return rc > 0;
  }
}

}  // namespace

const char* ToString(IoStatus s) {
  switch (s) {
    case IoStatus::kOk:
      return "ok";
    case IoStatus::kTimeout:
      return "timeout";
    case IoStatus::kClosed:
      return "closed";
  }
  return "unknown";
}

Endpoint ParseEndpoint(const std::string& text) {
  const std::size_t colon = text.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == text.size()) {
    throw std::invalid_argument("\"" + text + "\": expected HOST:PORT, e.g. 127.0.0.1:7878");
  }
  Endpoint e;
  e.host = text.substr(0, colon);
  const std::string port = text.substr(colon + 1);
  unsigned long value = 0;
  for (const char c : port) {
    if (c < '0' || c > '9' || value > 65535) {
      throw std::invalid_argument("\"" + text + "\": the port is not a number in [0, 65535]");
    }
    value = value * 10 + static_cast<unsigned long>(c - '0');
  }
  if (value > 65535) {
    throw std::invalid_argument("\"" + text + "\": the port is not a number in [0, 65535]");
  }
  e.port = static_cast<uint16_t>(value);
  return e;
}

SocketFd& SocketFd::operator=(SocketFd&& o) noexcept {
  if (this != &o) {
    Reset();
    fd_ = o.Release();
  }
  return *this;
}

int SocketFd::Release() {
  const int fd = fd_;
  fd_ = -1;
  return fd;
}

void SocketFd::Reset() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

TcpConnection TcpConnection::Connect(const Endpoint& to, int timeout_ms) {
  const std::string name = "connect to " + to.ToString();
  const sockaddr_in a = ToSockaddr(to);
  SocketFd fd = NewSocket(SOCK_STREAM, name);
  const int flags = ::fcntl(fd.get(), F_GETFL, 0);
  ::fcntl(fd.get(), F_SETFL, flags | O_NONBLOCK);
  int rc = ::connect(fd.get(), reinterpret_cast<const sockaddr*>(&a), sizeof a);
  if (rc != 0 && errno != EINPROGRESS) throw SocketError(name + ": " + Errno());
  if (rc != 0) {
    if (!WaitFor(fd.get(), POLLOUT, timeout_ms)) {
      throw SocketError(name + ": timed out after " + std::to_string(timeout_ms) + " ms");
    }
    int err = 0;
    socklen_t len = sizeof err;
    ::getsockopt(fd.get(), SOL_SOCKET, SO_ERROR, &err, &len);
    if (err != 0) throw SocketError(name + ": " + std::strerror(err));
  }
  ::fcntl(fd.get(), F_SETFL, flags);
  const int one = 1;
  ::setsockopt(fd.get(), IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  return TcpConnection(std::move(fd), to.ToString());
}

IoStatus TcpConnection::Read(std::string* out, int timeout_ms, std::size_t max_bytes) {
  if (!fd_.valid()) return IoStatus::kClosed;
  if (!WaitFor(fd_.get(), POLLIN, timeout_ms)) return IoStatus::kTimeout;
  const std::size_t old = out->size();
  out->resize(old + max_bytes);
  ssize_t n;
  do {
    n = ::recv(fd_.get(), out->data() + old, max_bytes, 0);
  } while (n < 0 && errno == EINTR);
  if (n <= 0) {
    out->resize(old);
    if (n == 0 || errno == ECONNRESET) return IoStatus::kClosed;
    if (errno == EAGAIN || errno == EWOULDBLOCK) return IoStatus::kTimeout;
    throw SocketError(peer_ + ": recv(): " + Errno());
  }
  out->resize(old + static_cast<std::size_t>(n));
  return IoStatus::kOk;
}

IoStatus TcpConnection::WriteAll(std::string_view bytes, int timeout_ms) {
  if (!fd_.valid()) return IoStatus::kClosed;
  while (!bytes.empty()) {
    short revents = 0;
    if (!WaitFor(fd_.get(), POLLOUT, timeout_ms, &revents)) return IoStatus::kTimeout;
    if (revents & (POLLERR | POLLHUP)) return IoStatus::kClosed;
    const ssize_t n = ::send(fd_.get(), bytes.data(), bytes.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
    if (n < 0) {
      if (errno == EINTR || errno == EAGAIN || errno == EWOULDBLOCK) continue;
      if (errno == EPIPE || errno == ECONNRESET) return IoStatus::kClosed;
      throw SocketError(peer_ + ": send(): " + Errno());
    }
    bytes.remove_prefix(static_cast<std::size_t>(n));
  }
  return IoStatus::kOk;
}

void TcpConnection::ShutdownWrite() {
  if (fd_.valid()) ::shutdown(fd_.get(), SHUT_WR);
}

TcpListener::TcpListener(const Endpoint& at, int backlog) {
  const std::string name = "listen on " + at.ToString();
  const sockaddr_in a = ToSockaddr(at);
  fd_ = NewSocket(SOCK_STREAM, name);
  const int one = 1;
  ::setsockopt(fd_.get(), SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  if (::bind(fd_.get(), reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0) {
    throw SocketError(name + ": bind(): " + Errno());
  }
  if (::listen(fd_.get(), backlog) != 0) throw SocketError(name + ": listen(): " + Errno());
  port_ = BoundPort(fd_.get());
}

IoStatus TcpListener::Accept(TcpConnection* out, int timeout_ms) {
  if (!WaitFor(fd_.get(), POLLIN, timeout_ms)) return IoStatus::kTimeout;
  sockaddr_in a{};
  socklen_t len = sizeof a;
  SocketFd fd(::accept4(fd_.get(), reinterpret_cast<sockaddr*>(&a), &len, SOCK_CLOEXEC));
  if (!fd.valid()) {
    if (errno == EINTR || errno == EAGAIN || errno == ECONNABORTED) return IoStatus::kTimeout;
    throw SocketError("accept on port " + std::to_string(port_) + ": " + Errno());
  }
  const int one = 1;
  ::setsockopt(fd.get(), IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  *out = TcpConnection(std::move(fd), ToString(a));
  return IoStatus::kOk;
}

UdpSocket UdpSocket::Bind(const Endpoint& at, int receive_buffer_bytes) {
  const std::string name = "UDP bind on " + at.ToString();
  const sockaddr_in a = ToSockaddr(at);
  UdpSocket s;
  s.fd_ = NewSocket(SOCK_DGRAM, name);
  const int one = 1;
  ::setsockopt(s.fd_.get(), SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  // Best effort: the kernel caps SO_RCVBUF at net.core.rmem_max for unprivileged users.
  ::setsockopt(s.fd_.get(), SOL_SOCKET, SO_RCVBUF, &receive_buffer_bytes,
               sizeof receive_buffer_bytes);
  if (::bind(s.fd_.get(), reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0) {
    throw SocketError(name + ": bind(): " + Errno());
  }
  s.port_ = BoundPort(s.fd_.get());
  return s;
}

UdpSocket UdpSocket::ForSending() {
  UdpSocket s;
  s.fd_ = NewSocket(SOCK_DGRAM, "UDP sender");
  return s;
}

IoStatus UdpSocket::Receive(std::string* payload, int timeout_ms) {
  if (!WaitFor(fd_.get(), POLLIN, timeout_ms)) return IoStatus::kTimeout;
  payload->resize(65536);
  ssize_t n;
  do {
    n = ::recv(fd_.get(), payload->data(), payload->size(), MSG_DONTWAIT);
  } while (n < 0 && errno == EINTR);
  if (n < 0) {
    payload->clear();
    if (errno == EAGAIN || errno == EWOULDBLOCK) return IoStatus::kTimeout;
    throw SocketError("UDP port " + std::to_string(port_) + ": recv(): " + Errno());
  }
  payload->resize(static_cast<std::size_t>(n));
  return IoStatus::kOk;
}

void UdpSocket::SendTo(const Endpoint& to, std::string_view payload) {
  const sockaddr_in a = ToSockaddr(to);
  const ssize_t n = ::sendto(fd_.get(), payload.data(), payload.size(), MSG_NOSIGNAL,
                             reinterpret_cast<const sockaddr*>(&a), sizeof a);
  if (n < 0 || static_cast<std::size_t>(n) != payload.size()) {
    throw SocketError("UDP send to " + to.ToString() + ": " + Errno());
  }
}

}  // namespace roomex::io
