// ARCOS framing: 0xFA 0xFB COUNT ID data CHK_HI CHK_LO, the checksum, command arguments, bounded
// readers/writers for packet bodies and a receiver that turns a byte stream into packets.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace tracklab::arcos {

inline constexpr std::uint8_t kHeader0 = 0xFA, kHeader1 = 0xFB;
inline constexpr std::size_t kMaxCount = 200;            // COUNT: ID + data + 2 checksum bytes
inline constexpr std::size_t kMaxData = kMaxCount - 3;   // data bytes after the ID
inline constexpr std::size_t kMaxFrame = kMaxCount + 3;  // header + COUNT + COUNT bytes

// Command numbers, client to robot.
namespace cmd {
inline constexpr std::uint8_t kPulse = 0, kSync0 = 0, kOpen = 1, kSync1 = 1, kClose = 2, kSync2 = 2,
                              kEnable = 4, kSetA = 5, kSetV = 6, kSetO = 7, kMove = 8, kRotate = 9,
                              kSetRv = 10, kVel = 11, kHead = 12, kDHead = 13, kConfig = 18,
                              kEncoder = 19, kSetRvDir = 20, kRVel = 21, kSetRa = 23, kSonar = 28,
                              kStop = 29, kVel2 = 32, kHostBaud = 50, kEStop = 55,
                              kBatteryInfo = 62;
// Further ARCOS commands the server handles: POLLING (sonar order, string), BUMPSTALL (0..3),
// SONAR_CYCLE (ms per disc), and ones it accepts without modelling (see server.cpp).
inline constexpr std::uint8_t kPolling = 3, kBumpStall = 44, kSonarCycle = 48;
// tracklab's extension, not ARCOS: STEP n lets a `serve --lockstep` world advance n more report
// cycles; STEP 0 in an open session sends the present instant's report at once (a lockstep
// client's t = 0). An ARCOS robot ignores the unknown ID, so a client may send it to any robot.
inline constexpr std::uint8_t kStep = 200;
}  // namespace cmd

// Packet types, robot to client.
namespace type {
inline constexpr std::uint8_t kSipStopped = 0x32, kSipMoving = 0x33, kConfig = 0x20,
                              kEncoder = 0x90;
}

// Argument type bytes.
inline constexpr std::uint8_t kArgPositive = 0x3B, kArgNegative = 0x1B, kArgString = 0x2B;

// The checksum over ID..last data byte: 16-bit big-endian word sums, a trailing odd byte XORed.
std::uint16_t checksum(std::span<const std::uint8_t> body);

// One received or to-be-sent packet: ID and data, checksum stripped. Fixed storage, no heap.
class Packet {
 public:
  Packet() = default;
  Packet(std::uint8_t id, std::span<const std::uint8_t> data);  // throws if data > kMaxData
  std::uint8_t id() const { return id_; }
  std::span<const std::uint8_t> data() const { return {data_.data(), size_}; }

 private:
  std::uint8_t id_ = 0;
  std::uint8_t size_ = 0;
  std::array<std::uint8_t, kMaxData> data_{};
};

// The framed bytes of a packet, header to checksum.
std::vector<std::uint8_t> frame(const Packet& p);
std::vector<std::uint8_t> frame(std::uint8_t id, std::span<const std::uint8_t> data = {});

// Command builders. Integer magnitudes above 65535 throw std::invalid_argument.
std::vector<std::uint8_t> command(std::uint8_t id);
std::vector<std::uint8_t> command(std::uint8_t id, int value);
std::vector<std::uint8_t> command(std::uint8_t id, std::string_view text);
// VEL2: per-wheel speeds in 20 mm/s units, each -128..127.
std::vector<std::uint8_t> command_vel2(int left, int right);

// A command's argument as the robot sees it.
struct Argument {
  enum class Kind { kNone, kInt, kString, kMalformed } kind = Kind::kNone;
  int value = 0;     // signed, from the type byte and the magnitude
  std::string text;  // kString only
};
Argument parse_argument(const Packet& p);
// VEL2's argument, rebuilt as a signed 16-bit value and split: {left, right}.
std::pair<int, int> split_vel2(int value);

// Little-endian reads that never run past the span; a short read sets failed() and returns 0.
class Reader {
 public:
  explicit Reader(std::span<const std::uint8_t> d) : d_(d) {}
  std::uint8_t u8();
  std::int8_t i8() { return static_cast<std::int8_t>(u8()); }
  std::uint16_t u16();
  std::int16_t i16() { return static_cast<std::int16_t>(u16()); }
  std::int32_t i32();
  std::string str();  // NUL-terminated; fails if no NUL before the end
  std::size_t remaining() const { return failed_ ? 0 : d_.size() - pos_; }
  bool failed() const { return failed_; }

 private:
  std::span<const std::uint8_t> d_;
  std::size_t pos_ = 0;
  bool failed_ = false;
};

// Little-endian writes into a packet body.
class Writer {
 public:
  void u8(std::uint8_t v) { b_.push_back(v); }
  void i8(std::int8_t v) { u8(static_cast<std::uint8_t>(v)); }
  void u16(std::uint16_t v) {
    u8(v & 0xFF);
    u8(v >> 8);
  }
  void i16(std::int16_t v) { u16(static_cast<std::uint16_t>(v)); }
  void i32(std::int32_t v);
  void str(std::string_view s);  // NUL-terminated
  const std::vector<std::uint8_t>& bytes() const { return b_; }

 private:
  std::vector<std::uint8_t> b_;
};

// Byte stream to packets: hunts for 0xFA 0xFB, bounds COUNT to 3..200, checks the checksum, and
// on any failure resumes the hunt one byte after the rejected header.
class Receiver {
 public:
  struct Stats {
    std::uint64_t packets = 0;        // delivered
    std::uint64_t bad_checksum = 0;   // frames rejected by their checksum
    std::uint64_t bad_count = 0;      // headers with COUNT outside 3..200
    std::uint64_t dropped_bytes = 0;  // bytes that ended up in no delivered packet
  };
  void feed(std::span<const std::uint8_t> bytes);
  std::optional<Packet> next();  // the next complete, valid packet, if any
  const Stats& stats() const { return stats_; }
  void reset();  // forget buffered bytes (stats kept)

 private:
  std::vector<std::uint8_t> buf_;
  std::size_t start_ = 0;
  Stats stats_;
};

// One line for logs and --dry-run, e.g. "VEL 250" or "SIP moving x=12 ...".
std::string describe_command(const Packet& p);
std::string command_name(std::uint8_t id);

}  // namespace tracklab::arcos
