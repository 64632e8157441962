// Byte pipes the ARCOS stream runs over: TCP (client and listener, loopback in tests) and a serial
// line (termios raw 8N1, also a pseudo-terminal). All descriptors are non-blocking; waits are
// bounded by explicit timeouts.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>

namespace tracklab::arcos {

// The peer closed the stream or the descriptor failed.
struct TransportError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class Transport {
 public:
  virtual ~Transport();
  // Writes everything or throws TransportError (also when the peer stops reading for `timeout`).
  virtual void write(std::span<const std::uint8_t> bytes,
                     std::chrono::milliseconds timeout = std::chrono::milliseconds(1000));
  // Waits up to `timeout` for bytes; returns how many were read, 0 on timeout; throws on EOF.
  virtual std::size_t read(std::span<std::uint8_t> buf, std::chrono::milliseconds timeout);
  // Writes what the descriptor takes now, never waiting: the byte count, 0 when it would block.
  // Throws TransportError when the peer is gone. For a server that must not stall on one client.
  std::size_t write_some(std::span<const std::uint8_t> bytes);
  // Sockets only: caps the kernel's send buffer (SO_SNDBUF), so bytes a peer does not read pile
  // up where the caller can count them rather than in the kernel. Others ignore it.
  void limit_send_buffer(int bytes);
  // Serial only: changes the line rate (HOSTBAUD); other transports ignore it.
  virtual void set_baud(int /*baud*/) {}
  int fd() const { return fd_; }
  const std::string& description() const { return what_; }
  void close();

 protected:
  Transport(int fd, std::string what, bool socket);

 private:
  int fd_ = -1;
  std::string what_;
  bool socket_ = false;
};

// "host:port", "[v6]:port", "host" (default port) -> host and port; throws std::invalid_argument.
std::pair<std::string, int> parse_host_port(const std::string& s, int default_port);

// A connected TCP stream.
class TcpTransport : public Transport {
 public:
  static std::unique_ptr<TcpTransport> connect(const std::string& host, int port,
                                               std::chrono::milliseconds timeout);
  static std::unique_ptr<TcpTransport> adopt(int fd, std::string peer);  // an accepted socket

 private:
  using Transport::Transport;
};

// A listening TCP socket (SO_REUSEADDR); port 0 picks a free one.
class TcpListener {
 public:
  TcpListener(const std::string& host, int port);
  ~TcpListener();
  TcpListener(const TcpListener&) = delete;
  TcpListener& operator=(const TcpListener&) = delete;
  int port() const { return port_; }
  int fd() const { return fd_; }
  // A pending connection, or nullptr if none is waiting.
  std::unique_ptr<TcpTransport> accept();

 private:
  int fd_ = -1;
  int port_ = 0;
};

// A serial device (or pty slave) in raw 8N1 mode, no flow control.
class SerialTransport : public Transport {
 public:
  static std::unique_ptr<SerialTransport> open(const std::string& device, int baud = 9600);
  // Takes over an already open descriptor (e.g. a pty master) and puts it in raw mode.
  static std::unique_ptr<SerialTransport> adopt(int fd, std::string what, int baud = 9600);
  void set_baud(int baud) override;
  int baud() const { return baud_; }

 private:
  using Transport::Transport;
  int baud_ = 9600;
};

// HOSTBAUD's argument for a rate (0=9600 ... 4=115200), -1 if not offered.
int hostbaud_code(int baud);
int hostbaud_rate(int code);  // inverse; -1 for an unknown code

}  // namespace tracklab::arcos
