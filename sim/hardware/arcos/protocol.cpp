#include "sim/hardware/arcos/protocol.hpp"

#include <algorithm>
#include <cstdlib>
#include <stdexcept>

namespace tracklab::arcos {

std::uint16_t checksum(std::span<const std::uint8_t> b) {
  unsigned c = 0;
  std::size_t i = 0;
  for (; i + 1 < b.size(); i += 2) c = (c + ((b[i] << 8) | b[i + 1])) & 0xFFFF;
  if (i < b.size()) c ^= b[i];
  return static_cast<std::uint16_t>(c);
}

Packet::Packet(std::uint8_t id, std::span<const std::uint8_t> data) : id_(id) {
  if (data.size() > kMaxData)
    throw std::invalid_argument("ARCOS packet data of " + std::to_string(data.size()) +
                                " bytes exceeds " + std::to_string(kMaxData));
  std::copy(data.begin(), data.end(), data_.begin());
  size_ = static_cast<std::uint8_t>(data.size());
}

std::vector<std::uint8_t> frame(std::uint8_t id, std::span<const std::uint8_t> data) {
  if (data.size() > kMaxData)
    throw std::invalid_argument("ARCOS packet data of " + std::to_string(data.size()) +
                                " bytes exceeds " + std::to_string(kMaxData));
  std::vector<std::uint8_t> out;
  out.reserve(data.size() + 6);
  out.push_back(kHeader0);
  out.push_back(kHeader1);
  out.push_back(static_cast<std::uint8_t>(data.size() + 3));
  out.push_back(id);
  out.insert(out.end(), data.begin(), data.end());
  std::uint16_t c = checksum(std::span(out).subspan(3));
  out.push_back(c >> 8);
  out.push_back(c & 0xFF);
  return out;
}

std::vector<std::uint8_t> frame(const Packet& p) {
  return frame(p.id(), p.data());
}

std::vector<std::uint8_t> command(std::uint8_t id) {
  return frame(id);
}

std::vector<std::uint8_t> command(std::uint8_t id, int value) {
  if (value > 65535 || value < -65535)
    throw std::invalid_argument("ARCOS integer argument " + std::to_string(value) +
                                " is out of range (|v| <= 65535)");
  unsigned mag = static_cast<unsigned>(std::abs(value));
  std::uint8_t d[3] = {value < 0 ? kArgNegative : kArgPositive,
                       static_cast<std::uint8_t>(mag & 0xFF), static_cast<std::uint8_t>(mag >> 8)};
  return frame(id, d);
}

std::vector<std::uint8_t> command(std::uint8_t id, std::string_view text) {
  if (text.size() > kMaxData - 2) throw std::invalid_argument("ARCOS string argument too long");
  std::vector<std::uint8_t> d{kArgString, static_cast<std::uint8_t>(text.size())};
  d.insert(d.end(), text.begin(), text.end());
  return frame(id, d);
}

std::vector<std::uint8_t> command_vel2(int left, int right) {
  if (left < -128 || left > 127 || right < -128 || right > 127)
    throw std::invalid_argument("VEL2 wheel values must be -128..127");
  auto raw = static_cast<std::uint16_t>((static_cast<std::uint8_t>(left) << 8) |
                                        static_cast<std::uint8_t>(right));
  return command(cmd::kVel2, static_cast<int>(static_cast<std::int16_t>(raw)));
}

std::pair<int, int> split_vel2(int value) {
  auto raw = static_cast<std::uint16_t>(value);  // modulo 2^16: the signed 16-bit rebuilt
  return {static_cast<std::int8_t>(raw >> 8), static_cast<std::int8_t>(raw & 0xFF)};
}

Argument parse_argument(const Packet& p) {
  Argument a;
  auto d = p.data();
  if (d.empty()) return a;
  if (d[0] == kArgPositive || d[0] == kArgNegative) {
    if (d.size() < 3) {
      a.kind = Argument::Kind::kMalformed;
      return a;
    }
    int mag = d[1] | (d[2] << 8);
    a.kind = Argument::Kind::kInt;
    a.value = d[0] == kArgNegative ? -mag : mag;
    return a;
  }
  if (d[0] == kArgString) {
    if (d.size() < 2 || d.size() < 2u + d[1]) {
      a.kind = Argument::Kind::kMalformed;
      return a;
    }
    a.kind = Argument::Kind::kString;
    a.text.assign(reinterpret_cast<const char*>(d.data() + 2), d[1]);
    return a;
  }
  a.kind = Argument::Kind::kMalformed;
  return a;
}

std::uint8_t Reader::u8() {
  if (failed_ || pos_ >= d_.size()) {
    failed_ = true;
    return 0;
  }
  return d_[pos_++];
}

std::uint16_t Reader::u16() {
  if (failed_ || d_.size() - pos_ < 2) {
    failed_ = true;
    return 0;
  }
  std::uint16_t v = d_[pos_] | (d_[pos_ + 1] << 8);
  pos_ += 2;
  return v;
}

std::int32_t Reader::i32() {
  if (failed_ || d_.size() - pos_ < 4) {
    failed_ = true;
    return 0;
  }
  std::uint32_t v = 0;
  for (int k = 3; k >= 0; --k) v = (v << 8) | d_[pos_ + k];
  pos_ += 4;
  return static_cast<std::int32_t>(v);
}

std::string Reader::str() {
  if (failed_) return {};
  auto end = std::find(d_.begin() + pos_, d_.end(), 0);
  if (end == d_.end()) {
    failed_ = true;
    return {};
  }
  std::string s(d_.begin() + pos_, end);
  pos_ = static_cast<std::size_t>(end - d_.begin()) + 1;
  return s;
}

void Writer::i32(std::int32_t v) {
  auto u = static_cast<std::uint32_t>(v);
  for (int k = 0; k < 4; ++k) u8((u >> (8 * k)) & 0xFF);
}

void Writer::str(std::string_view s) {
  b_.insert(b_.end(), s.begin(), s.end());
  b_.push_back(0);
}

void Receiver::feed(std::span<const std::uint8_t> bytes) {
  // Compact before growing so the buffer stays bounded by one frame plus the new chunk.
  if (start_ > 0) {
    buf_.erase(buf_.begin(), buf_.begin() + static_cast<std::ptrdiff_t>(start_));
    start_ = 0;
  }
  buf_.insert(buf_.end(), bytes.begin(), bytes.end());
}

void Receiver::reset() {
  buf_.clear();
  start_ = 0;
}

std::optional<Packet> Receiver::next() {
  for (;;) {
    std::size_t n = buf_.size() - start_;
    const std::uint8_t* b = buf_.data() + start_;
    // Hunt for the two header bytes.
    std::size_t i = 0;
    while (i < n && !(b[i] == kHeader0 && (i + 1 == n || b[i + 1] == kHeader1))) ++i;
    stats_.dropped_bytes += i;
    start_ += i;
    n -= i;
    b += i;
    if (n < 3) return std::nullopt;  // header (or its first byte) and COUNT not all here yet
    std::size_t count = b[2];
    if (count < 3 || count > kMaxCount) {
      ++stats_.bad_count;
      ++stats_.dropped_bytes;
      ++start_;
      continue;
    }
    if (n < 3 + count) return std::nullopt;
    std::span<const std::uint8_t> body(b + 3, count - 2);
    std::uint16_t want = static_cast<std::uint16_t>((b[1 + count] << 8) | b[2 + count]);
    if (checksum(body) != want) {
      ++stats_.bad_checksum;
      ++stats_.dropped_bytes;
      ++start_;  // resume the hunt inside the rejected frame: a real header may hide there
      continue;
    }
    Packet p(body[0], body.subspan(1));
    start_ += 3 + count;
    ++stats_.packets;
    return p;
  }
}

std::string command_name(std::uint8_t id) {
  switch (id) {
    case cmd::kPulse:
      return "PULSE";
    case cmd::kOpen:
      return "OPEN";
    case cmd::kClose:
      return "CLOSE";
    case cmd::kEnable:
      return "ENABLE";
    case cmd::kSetA:
      return "SETA";
    case cmd::kSetV:
      return "SETV";
    case cmd::kSetO:
      return "SETO";
    case cmd::kMove:
      return "MOVE";
    case cmd::kRotate:
      return "ROTATE";
    case cmd::kSetRv:
      return "SETRV";
    case cmd::kVel:
      return "VEL";
    case cmd::kHead:
      return "HEAD";
    case cmd::kDHead:
      return "DHEAD";
    case cmd::kConfig:
      return "CONFIG";
    case cmd::kStep:
      return "STEP";
    case cmd::kEncoder:
      return "ENCODER";
    case cmd::kSetRvDir:
      return "SETRVDIR";
    case cmd::kRVel:
      return "RVEL";
    case cmd::kSetRa:
      return "SETRA";
    case cmd::kSonar:
      return "SONAR";
    case cmd::kStop:
      return "STOP";
    case cmd::kVel2:
      return "VEL2";
    case cmd::kHostBaud:
      return "HOSTBAUD";
    case cmd::kEStop:
      return "ESTOP";
    case cmd::kBatteryInfo:
      return "BATTERYINFO";
    case cmd::kPolling:
      return "POLLING";
    case cmd::kBumpStall:
      return "BUMPSTALL";
    case cmd::kSonarCycle:
      return "SONAR_CYCLE";
    default:
      return "UNKNOWN(" + std::to_string(id) + ")";
  }
}

std::string describe_command(const Packet& p) {
  std::string s = command_name(p.id());
  Argument a = parse_argument(p);
  switch (a.kind) {
    case Argument::Kind::kNone:
      break;
    case Argument::Kind::kInt:
      if (p.id() == cmd::kVel2) {
        auto [l, r] = split_vel2(a.value);
        s += " left=" + std::to_string(l) + " right=" + std::to_string(r);
      } else {
        s += " " + std::to_string(a.value);
      }
      break;
    case Argument::Kind::kString:
      s += " \"" + a.text + "\"";
      break;
    case Argument::Kind::kMalformed:
      s += " <malformed argument>";
      break;
  }
  return s;
}

}  // namespace tracklab::arcos
