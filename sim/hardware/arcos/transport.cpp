#include "sim/hardware/arcos/transport.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace tracklab::arcos {

namespace {

std::string errno_text(const std::string& what) {
  return what + ": " + std::strerror(errno);
}

void set_nonblocking(int fd) {
  int fl = ::fcntl(fd, F_GETFL);
  if (fl < 0 || ::fcntl(fd, F_SETFL, fl | O_NONBLOCK) < 0)
    throw TransportError(errno_text("fcntl(O_NONBLOCK)"));
}

int wait_fd(int fd, short events, std::chrono::milliseconds timeout) {
  pollfd p{fd, events, 0};
  for (;;) {
    int r = ::poll(&p, 1, static_cast<int>(timeout.count()));
    if (r < 0 && errno == EINTR) continue;
    if (r < 0) throw TransportError(errno_text("poll"));
    return r == 0 ? 0 : p.revents;
  }
}

speed_t speed_constant(int baud) {
  switch (baud) {
    case 9600:
      return B9600;
    case 19200:
      return B19200;
    case 38400:
      return B38400;
    case 57600:
      return B57600;
    case 115200:
      return B115200;
    default:
      throw std::invalid_argument("unsupported serial rate " + std::to_string(baud));
  }
}

void configure_serial(int fd, int baud, const std::string& what) {
  termios t{};
  if (::tcgetattr(fd, &t) < 0) throw TransportError(errno_text("tcgetattr " + what));
  ::cfmakeraw(&t);
  t.c_cflag &= ~(CSTOPB | PARENB | CRTSCTS | CSIZE);
  t.c_cflag |= CS8 | CLOCAL | CREAD;
  t.c_iflag &= ~(IXON | IXOFF | IXANY);
  t.c_cc[VMIN] = 0;
  t.c_cc[VTIME] = 0;
  speed_t s = speed_constant(baud);
  ::cfsetispeed(&t, s);
  ::cfsetospeed(&t, s);
  if (::tcsetattr(fd, TCSANOW, &t) < 0) throw TransportError(errno_text("tcsetattr " + what));
}

}  // namespace

Transport::Transport(int fd, std::string what, bool socket)
    : fd_(fd), what_(std::move(what)), socket_(socket) {}

Transport::~Transport() {
  close();
}

void Transport::close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

void Transport::write(std::span<const std::uint8_t> bytes, std::chrono::milliseconds timeout) {
  if (fd_ < 0) throw TransportError(what_ + ": closed");
  auto deadline = std::chrono::steady_clock::now() + timeout;
  std::size_t done = 0;
  while (done < bytes.size()) {
    ssize_t n = socket_ ? ::send(fd_, bytes.data() + done, bytes.size() - done, MSG_NOSIGNAL)
                        : ::write(fd_, bytes.data() + done, bytes.size() - done);
    if (n > 0) {
      done += static_cast<std::size_t>(n);
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
      auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
          deadline - std::chrono::steady_clock::now());
      if (left.count() <= 0 || wait_fd(fd_, POLLOUT, left) == 0)
        throw TransportError(what_ + ": peer stopped reading (write timed out)");
      continue;
    }
    throw TransportError(errno_text(what_ + ": write"));
  }
}

std::size_t Transport::write_some(std::span<const std::uint8_t> bytes) {
  if (fd_ < 0) throw TransportError(what_ + ": closed");
  for (;;) {
    ssize_t n = socket_ ? ::send(fd_, bytes.data(), bytes.size(), MSG_NOSIGNAL | MSG_DONTWAIT)
                        : ::write(fd_, bytes.data(), bytes.size());
    if (n >= 0) return static_cast<std::size_t>(n);
    if (errno == EINTR) continue;
    if (errno == EAGAIN || errno == EWOULDBLOCK) return 0;
    throw TransportError(errno_text(what_ + ": write"));
  }
}

void Transport::limit_send_buffer(int bytes) {
  if (socket_ && fd_ >= 0) ::setsockopt(fd_, SOL_SOCKET, SO_SNDBUF, &bytes, sizeof bytes);
}

std::size_t Transport::read(std::span<std::uint8_t> buf, std::chrono::milliseconds timeout) {
  if (fd_ < 0) throw TransportError(what_ + ": closed");
  for (;;) {
    ssize_t n = ::read(fd_, buf.data(), buf.size());
    if (n > 0) return static_cast<std::size_t>(n);
    if (n == 0) {
      // A TTY with VMIN=0 returns 0 for "nothing yet"; a socket returns 0 only at EOF.
      if (socket_) throw TransportError(what_ + ": connection closed by peer");
    } else if (errno == EINTR) {
      continue;
    } else if (errno != EAGAIN && errno != EWOULDBLOCK) {
      // EIO on a pty master means the other side closed.
      throw TransportError(errno_text(what_ + ": read"));
    }
    if (timeout.count() <= 0) return 0;
    int ev = wait_fd(fd_, POLLIN, timeout);
    if (ev == 0) return 0;
    if ((ev & (POLLHUP | POLLERR)) && !(ev & POLLIN)) throw TransportError(what_ + ": hung up");
    timeout = std::chrono::milliseconds(0);
  }
}

std::pair<std::string, int> parse_host_port(const std::string& s, int default_port) {
  std::string host = s, port;
  if (!s.empty() && s[0] == '[') {
    auto close = s.find(']');
    if (close == std::string::npos) throw std::invalid_argument("bad address '" + s + "'");
    host = s.substr(1, close - 1);
    if (close + 1 < s.size()) {
      if (s[close + 1] != ':') throw std::invalid_argument("bad address '" + s + "'");
      port = s.substr(close + 2);
    }
  } else if (auto c = s.rfind(':'); c != std::string::npos && s.find(':') == c) {
    host = s.substr(0, c);
    port = s.substr(c + 1);
  }
  if (host.empty()) host = "127.0.0.1";
  int p = default_port;
  if (!port.empty()) {
    std::size_t used = 0;
    try {
      p = std::stoi(port, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != port.size() || p < 0 || p > 65535)
      throw std::invalid_argument("bad port in '" + s + "' (expected 0..65535)");
  }
  return {host, p};
}

std::unique_ptr<TcpTransport> TcpTransport::connect(const std::string& host, int port,
                                                    std::chrono::milliseconds timeout) {
  addrinfo hints{};
  hints.ai_socktype = SOCK_STREAM;
  addrinfo* res = nullptr;
  std::string where = host + ":" + std::to_string(port);
  if (int e = ::getaddrinfo(host.c_str(), std::to_string(port).c_str(), &hints, &res); e != 0)
    throw TransportError("resolve " + where + ": " + ::gai_strerror(e));
  std::string last = "no address";
  for (addrinfo* a = res; a; a = a->ai_next) {
    int fd = ::socket(a->ai_family, a->ai_socktype, a->ai_protocol);
    if (fd < 0) continue;
    set_nonblocking(fd);
    int r = ::connect(fd, a->ai_addr, a->ai_addrlen);
    if (r < 0 && errno == EINPROGRESS) {
      if (wait_fd(fd, POLLOUT, timeout) == 0) {
        errno = ETIMEDOUT;
        r = -1;
      } else {
        int err = 0;
        socklen_t len = sizeof err;
        ::getsockopt(fd, SOL_SOCKET, SO_ERROR, &err, &len);
        errno = err;
        r = err == 0 ? 0 : -1;
      }
    }
    if (r == 0) {
      ::freeaddrinfo(res);
      int one = 1;
      ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
      return std::unique_ptr<TcpTransport>(new TcpTransport(fd, "tcp " + where, true));
    }
    last = std::strerror(errno);
    ::close(fd);
  }
  ::freeaddrinfo(res);
  throw TransportError("connect " + where + ": " + last);
}

std::unique_ptr<TcpTransport> TcpTransport::adopt(int fd, std::string peer) {
  set_nonblocking(fd);
  int one = 1;
  ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  return std::unique_ptr<TcpTransport>(new TcpTransport(fd, "tcp " + peer, true));
}

TcpListener::TcpListener(const std::string& host, int port) {
  addrinfo hints{};
  hints.ai_socktype = SOCK_STREAM;
  hints.ai_flags = AI_PASSIVE | AI_NUMERICSERV;
  addrinfo* res = nullptr;
  std::string where = host + ":" + std::to_string(port);
  if (int e = ::getaddrinfo(host.c_str(), std::to_string(port).c_str(), &hints, &res); e != 0)
    throw TransportError("resolve " + where + ": " + ::gai_strerror(e));
  std::string last = "no address";
  for (addrinfo* a = res; a && fd_ < 0; a = a->ai_next) {
    int fd = ::socket(a->ai_family, a->ai_socktype, a->ai_protocol);
    if (fd < 0) continue;
    int one = 1;
    ::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    if (::bind(fd, a->ai_addr, a->ai_addrlen) == 0 && ::listen(fd, 4) == 0) {
      fd_ = fd;
      sockaddr_storage ss{};
      socklen_t len = sizeof ss;
      ::getsockname(fd, reinterpret_cast<sockaddr*>(&ss), &len);
      port_ = ntohs(ss.ss_family == AF_INET6 ? reinterpret_cast<sockaddr_in6*>(&ss)->sin6_port
                                             : reinterpret_cast<sockaddr_in*>(&ss)->sin_port);
    } else {
      last = std::strerror(errno);
      ::close(fd);
    }
  }
  ::freeaddrinfo(res);
  if (fd_ < 0) throw TransportError("listen on " + where + ": " + last);
  set_nonblocking(fd_);
}

TcpListener::~TcpListener() {
  if (fd_ >= 0) ::close(fd_);
}

std::unique_ptr<TcpTransport> TcpListener::accept() {
  sockaddr_storage ss{};
  socklen_t len = sizeof ss;
  int fd = ::accept(fd_, reinterpret_cast<sockaddr*>(&ss), &len);
  if (fd < 0) return nullptr;
  char host[NI_MAXHOST] = "?", serv[NI_MAXSERV] = "?";
  ::getnameinfo(reinterpret_cast<sockaddr*>(&ss), len, host, sizeof host, serv, sizeof serv,
                NI_NUMERICHOST | NI_NUMERICSERV);
  return TcpTransport::adopt(fd, std::string(host) + ":" + serv);
}

std::unique_ptr<SerialTransport> SerialTransport::open(const std::string& device, int baud) {
  int fd = ::open(device.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) throw TransportError(errno_text("open serial " + device));
  return adopt(fd, device, baud);
}

std::unique_ptr<SerialTransport> SerialTransport::adopt(int fd, std::string what, int baud) {
  std::unique_ptr<SerialTransport> t(new SerialTransport(fd, "serial " + what, false));
  set_nonblocking(fd);
  configure_serial(fd, baud, what);
  t->baud_ = baud;
  return t;
}

void SerialTransport::set_baud(int baud) {
  ::tcdrain(fd());
  configure_serial(fd(), baud, description());
  baud_ = baud;
}

int hostbaud_code(int baud) {
  static constexpr int rates[] = {9600, 19200, 38400, 57600, 115200};
  for (int i = 0; i < 5; ++i)
    if (rates[i] == baud) return i;
  return -1;
}

int hostbaud_rate(int code) {
  static constexpr int rates[] = {9600, 19200, 38400, 57600, 115200};
  return code >= 0 && code < 5 ? rates[code] : -1;
}

}  // namespace tracklab::arcos
