#pragma once
// Shared by the stream tests: a UDP socket on a loopback port of its own (what a receiving tool
// or a commanding client is), and a free port for a server to bind.

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <optional>
#include <vector>

namespace mocap::stream {

class LoopbackUdp {
 public:
  LoopbackUdp() {
    fd_ = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_in a = Loopback(0);
    EXPECT_EQ(bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
    socklen_t n = sizeof a;
    getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &n);
    port_ = ntohs(a.sin_port);
  }
  ~LoopbackUdp() { close(fd_); }
  LoopbackUdp(const LoopbackUdp&) = delete;
  LoopbackUdp& operator=(const LoopbackUdp&) = delete;

  int port() const { return port_; }
  void Send(int port, const std::vector<unsigned char>& data) const {
    const sockaddr_in a = Loopback(port);
    ASSERT_EQ(
        sendto(fd_, data.data(), data.size(), 0, reinterpret_cast<const sockaddr*>(&a), sizeof a),
        static_cast<ssize_t>(data.size()))
        << std::strerror(errno);
  }
  // The next datagram within timeout_ms, or nullopt.
  std::optional<std::vector<unsigned char>> Receive(int timeout_ms = 2000) const {
    pollfd p{fd_, POLLIN, 0};
    if (poll(&p, 1, timeout_ms) <= 0) return std::nullopt;
    std::vector<unsigned char> data(65536);
    const ssize_t n = recv(fd_, data.data(), data.size(), 0);
    if (n < 0) return std::nullopt;
    data.resize(n);
    return data;
  }

  static sockaddr_in Loopback(int port) {
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<uint16_t>(port));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    return a;
  }

 private:
  int fd_ = -1;
  int port_ = 0;
};

// A UDP port nobody on loopback holds now: the kernel's pick for a socket bound to port 0.
inline int FreeUdpPort() { return LoopbackUdp().port(); }

}  // namespace mocap::stream
