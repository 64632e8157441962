// Transports: address parsing, rate codes, and clear errors for what is not there.
#include <gtest/gtest.h>
#include <pty.h>
#include <termios.h>
#include <unistd.h>

#include "sim/hardware/arcos/transport.hpp"

namespace tracklab::arcos {
namespace {

using namespace std::chrono_literals;

TEST(ArcosTransport, ParsesHostAndPort) {
  EXPECT_EQ(parse_host_port("localhost:8101", 1), (std::pair<std::string, int>{"localhost", 8101}));
  EXPECT_EQ(parse_host_port("127.0.0.1", 8101), (std::pair<std::string, int>{"127.0.0.1", 8101}));
  EXPECT_EQ(parse_host_port("[::1]:8102", 1), (std::pair<std::string, int>{"::1", 8102}));
  EXPECT_EQ(parse_host_port(":9000", 1), (std::pair<std::string, int>{"127.0.0.1", 9000}));
  EXPECT_THROW(parse_host_port("host:80x", 1), std::invalid_argument);
  EXPECT_THROW(parse_host_port("host:70000", 1), std::invalid_argument);
  EXPECT_THROW(parse_host_port("[::1", 1), std::invalid_argument);
}

TEST(ArcosTransport, HostBaudCodes) {
  EXPECT_EQ(hostbaud_code(9600), 0);
  EXPECT_EQ(hostbaud_code(115200), 4);
  EXPECT_EQ(hostbaud_code(12345), -1);
  EXPECT_EQ(hostbaud_rate(2), 38400);
  EXPECT_EQ(hostbaud_rate(5), -1);
}

TEST(ArcosTransport, ClearErrorsForMissingPeers) {
  try {
    SerialTransport::open("/nonexistent/ttyUSB9");
    ADD_FAILURE();
  } catch (const TransportError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/ttyUSB9"), std::string::npos);
  }
  int port = 0;
  {
    TcpListener l("127.0.0.1", 0);  // a port that was free a moment ago and is closed now
    port = l.port();
  }
  EXPECT_THROW(TcpTransport::connect("127.0.0.1", port, 500ms), TransportError);
}

TEST(ArcosTransport, TcpOverIpv6LoopbackBothWays) {
  std::unique_ptr<TcpListener> l;
  try {
    l = std::make_unique<TcpListener>("::1", 0);
  } catch (const TransportError&) {
    GTEST_SKIP() << "no IPv6 loopback here";
  }
  auto c = TcpTransport::connect("::1", l->port(), 500ms);
  std::unique_ptr<TcpTransport> s;
  for (int i = 0; i < 100 && !s; ++i, usleep(2000)) s = l->accept();
  ASSERT_TRUE(s);
  std::uint8_t msg[] = {1, 2, 3}, buf[8];
  c->write(msg);
  EXPECT_EQ(s->read(buf, 500ms), 3u);
  EXPECT_EQ(buf[2], 3);
  c.reset();
  EXPECT_THROW(s->read(buf, 500ms), TransportError);  // EOF is an error, not "no data"
}

TEST(ArcosTransport, SerialIsRaw8N1AndSwitchesRate) {
  int m = -1, sl = -1;
  char name[128];
  ASSERT_EQ(::openpty(&m, &sl, name, nullptr, nullptr), 0);
  auto t = SerialTransport::open(name, 9600);
  termios tio{};
  ASSERT_EQ(::tcgetattr(t->fd(), &tio), 0);
  EXPECT_EQ(cfgetospeed(&tio), B9600);
  EXPECT_EQ(tio.c_cflag & CSIZE, static_cast<tcflag_t>(CS8));
  EXPECT_EQ(tio.c_cflag & (PARENB | CSTOPB | CRTSCTS), 0u);
  EXPECT_EQ(tio.c_lflag & (ICANON | ECHO), 0u);
  t->set_baud(115200);
  ASSERT_EQ(::tcgetattr(t->fd(), &tio), 0);
  EXPECT_EQ(cfgetospeed(&tio), B115200);
  EXPECT_THROW(t->set_baud(1234), std::invalid_argument);
  // Bytes pass unchanged, 0x0D and 0xFA included (no CR/LF translation in raw mode).
  std::uint8_t msg[] = {0xfa, 0xfb, 0x0d, 0x0a, 0x00, 0x11};
  t->write(msg);
  std::uint8_t buf[16];
  ssize_t n = 0;
  for (int i = 0; i < 100 && n < 6; ++i, usleep(1000)) {
    ssize_t r = ::read(m, buf + n, sizeof buf - n);
    if (r > 0) n += r;
  }
  ASSERT_EQ(n, 6);
  EXPECT_EQ(std::vector<std::uint8_t>(buf, buf + 6), std::vector<std::uint8_t>(msg, msg + 6));
  ::close(m);
  ::close(sl);
}

}  // namespace
}  // namespace tracklab::arcos
