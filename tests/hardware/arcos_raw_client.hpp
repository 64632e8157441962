// A bare ARCOS client over TCP for the tests: for what ArcosBackend would never do (fall
// silent, vanish mid-run, send junk). And a line that refuses HOSTBAUD's rate change.
#pragma once

#include <chrono>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include <fcntl.h>
#include <gtest/gtest.h>

#include "sim/hardware/arcos/packets.hpp"
#include "sim/hardware/arcos/protocol.hpp"
#include "sim/hardware/arcos/transport.hpp"

namespace tracklab::arcos::testing {

using namespace std::chrono_literals;

struct RawClient {
  std::unique_ptr<TcpTransport> t;
  Receiver rx;
  explicit RawClient(int port) : t(TcpTransport::connect("127.0.0.1", port, 1000ms)) {}
  void send(const std::vector<std::uint8_t>& b) { t->write(b); }
  std::optional<Packet> next(std::chrono::milliseconds timeout = 1000ms) {
    auto end = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < end) {
      if (auto p = rx.next()) return p;
      std::uint8_t buf[256];
      std::size_t n = t->read(buf, 20ms);
      rx.feed(std::span(buf, n));
    }
    return std::nullopt;
  }
  void handshake() {
    for (std::uint8_t s = 0; s < 3; ++s) {
      send(command(s));
      auto p = next();
      ASSERT_TRUE(p);
      ASSERT_EQ(p->id(), s);
    }
    send(command(cmd::kOpen));
    send(command(cmd::kEnable, 1));
  }
  MotorReport sip() {
    for (;;) {
      auto p = next();
      if (!p) throw std::runtime_error("no SIP");
      if (auto m = decode_motor_report(*p)) return *m;
    }
  }
};

// A serial line whose rate cannot be changed, as a USB adapter may refuse one (set_baud throws):
// a socket (one end of a socketpair) underneath.
class BaudRefusingLine : public Transport {
 public:
  explicit BaudRefusingLine(int fd) : Transport(fd, "refusing line", true) {
    ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) | O_NONBLOCK);
  }
  void set_baud(int baud) override {
    throw TransportError("tcsetattr: " + std::to_string(baud) + " baud not supported");
  }
};

}  // namespace tracklab::arcos::testing
