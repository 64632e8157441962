// The ARCOS framing, arguments, packets and receiver against the byte-exact vectors of
// shared/docs/arcos-protocol.md and hand-computed frames.
#include <gtest/gtest.h>

#include <cstdint>
#include <numbers>
#include <vector>

#include "sim/hardware/arcos/packets.hpp"
#include "sim/hardware/arcos/protocol.hpp"
#include "sim/hardware/arcos/units.hpp"

namespace tracklab::arcos {
namespace {

using Bytes = std::vector<std::uint8_t>;

Packet parse_one(const Bytes& b) {
  Receiver r;
  r.feed(b);
  auto p = r.next();
  EXPECT_TRUE(p.has_value());
  EXPECT_FALSE(r.next().has_value());
  EXPECT_EQ(r.stats().dropped_bytes, 0u);
  return p.value_or(Packet{});
}

TEST(ArcosChecksum, EvenLengthAddsBigEndianWords) {
  EXPECT_EQ(checksum(Bytes{0x01, 0x02, 0x03, 0x04}), 0x0406);
  EXPECT_EQ(checksum(Bytes{0xFF, 0xFF, 0x00, 0x02}), 0x0001);  // wraps at 16 bits
}

TEST(ArcosChecksum, OddLengthXorsTheLastByte) {
  EXPECT_EQ(checksum(Bytes{0x01, 0x02, 0x03}), 0x0101);  // adding would give 0x0105
  EXPECT_EQ(checksum(Bytes{0x01, 0x02, 0x02}), 0x0100);  // adding would give 0x0104
  EXPECT_EQ(checksum(Bytes{0x05}), 0x0005);
  EXPECT_EQ(checksum(Bytes{}), 0x0000);
}

struct Vector {
  const char* name;
  Bytes built;
  Bytes doc;
};

TEST(ArcosVectors, CommandsEncodeToTheDocumentedBytes) {
  const std::vector<Vector> v = {
      {"SYNC0", command(cmd::kSync0), {0xfa, 0xfb, 0x03, 0x00, 0x00, 0x00}},
      {"SYNC1", command(cmd::kSync1), {0xfa, 0xfb, 0x03, 0x01, 0x00, 0x01}},
      {"SYNC2", command(cmd::kSync2), {0xfa, 0xfb, 0x03, 0x02, 0x00, 0x02}},
      {"OPEN 1", command(cmd::kOpen, 1), {0xfa, 0xfb, 0x06, 0x01, 0x3b, 0x01, 0x00, 0x02, 0x3b}},
      {"ENABLE 1",
       command(cmd::kEnable, 1),
       {0xfa, 0xfb, 0x06, 0x04, 0x3b, 0x01, 0x00, 0x05, 0x3b}},
      {"VEL 250", command(cmd::kVel, 250), {0xfa, 0xfb, 0x06, 0x0b, 0x3b, 0xfa, 0x00, 0x05, 0x3b}},
      {"VEL -250",
       command(cmd::kVel, -250),
       {0xfa, 0xfb, 0x06, 0x0b, 0x1b, 0xfa, 0x00, 0x05, 0x1b}},
      {"RVEL -10",
       command(cmd::kRVel, -10),
       {0xfa, 0xfb, 0x06, 0x15, 0x1b, 0x0a, 0x00, 0x1f, 0x1b}},
      {"CONFIG 1",
       command(cmd::kConfig, 1),
       {0xfa, 0xfb, 0x06, 0x12, 0x3b, 0x01, 0x00, 0x13, 0x3b}},
      {"SETV 2200",
       command(cmd::kSetV, 2200),
       {0xfa, 0xfb, 0x06, 0x06, 0x3b, 0x98, 0x08, 0x9e, 0x43}},
      {"SETRV 500",
       command(cmd::kSetRv, 500),
       {0xfa, 0xfb, 0x06, 0x0a, 0x3b, 0xf4, 0x01, 0xfe, 0x3c}},
      {"ESTOP 1", command(cmd::kEStop, 1), {0xfa, 0xfb, 0x06, 0x37, 0x3b, 0x01, 0x00, 0x38, 0x3b}},
  };
  for (const auto& x : v) EXPECT_EQ(x.built, x.doc) << x.name;
}

TEST(ArcosVectors, CommandsDecodeFromTheDocumentedBytes) {
  struct D {
    Bytes doc;
    std::uint8_t id;
    Argument::Kind kind;
    int value;
  };
  const std::vector<D> v = {
      {{0xfa, 0xfb, 0x03, 0x00, 0x00, 0x00}, 0, Argument::Kind::kNone, 0},
      {{0xfa, 0xfb, 0x03, 0x01, 0x00, 0x01}, 1, Argument::Kind::kNone, 0},
      {{0xfa, 0xfb, 0x03, 0x02, 0x00, 0x02}, 2, Argument::Kind::kNone, 0},
      {{0xfa, 0xfb, 0x06, 0x01, 0x3b, 0x01, 0x00, 0x02, 0x3b}, 1, Argument::Kind::kInt, 1},
      {{0xfa, 0xfb, 0x06, 0x04, 0x3b, 0x01, 0x00, 0x05, 0x3b}, 4, Argument::Kind::kInt, 1},
      {{0xfa, 0xfb, 0x06, 0x0b, 0x3b, 0xfa, 0x00, 0x05, 0x3b}, 11, Argument::Kind::kInt, 250},
      {{0xfa, 0xfb, 0x06, 0x0b, 0x1b, 0xfa, 0x00, 0x05, 0x1b}, 11, Argument::Kind::kInt, -250},
      {{0xfa, 0xfb, 0x06, 0x15, 0x1b, 0x0a, 0x00, 0x1f, 0x1b}, 21, Argument::Kind::kInt, -10},
      {{0xfa, 0xfb, 0x06, 0x12, 0x3b, 0x01, 0x00, 0x13, 0x3b}, 18, Argument::Kind::kInt, 1},
      {{0xfa, 0xfb, 0x06, 0x06, 0x3b, 0x98, 0x08, 0x9e, 0x43}, 6, Argument::Kind::kInt, 2200},
      {{0xfa, 0xfb, 0x06, 0x0a, 0x3b, 0xf4, 0x01, 0xfe, 0x3c}, 10, Argument::Kind::kInt, 500},
      {{0xfa, 0xfb, 0x06, 0x37, 0x3b, 0x01, 0x00, 0x38, 0x3b}, 55, Argument::Kind::kInt, 1},
  };
  for (const auto& x : v) {
    Packet p = parse_one(x.doc);
    EXPECT_EQ(p.id(), x.id);
    Argument a = parse_argument(p);
    EXPECT_EQ(a.kind, x.kind);
    EXPECT_EQ(a.value, x.value);
  }
}

const Bytes kSync2Reply = {0xfa, 0xfb, 0x1d, 0x02, 0x4d, 0x6f, 0x62, 0x69, 0x6c, 0x65, 0x53,
                           0x69, 0x6d, 0x00, 0x50, 0x69, 0x6f, 0x6e, 0x65, 0x65, 0x72, 0x00,
                           0x70, 0x33, 0x64, 0x78, 0x2d, 0x73, 0x68, 0x00, 0x06, 0xda};

TEST(ArcosVectors, Sync2ReplyBothDirections) {
  EXPECT_EQ(encode(Identity{"MobileSim", "Pioneer", "p3dx-sh"}), kSync2Reply);
  auto id = decode_identity(parse_one(kSync2Reply));
  ASSERT_TRUE(id);
  EXPECT_EQ(id->name, "MobileSim");
  EXPECT_EQ(id->robot_class, "Pioneer");
  EXPECT_EQ(id->subclass, "p3dx-sh");
}

TEST(ArcosArguments, StringAndVel2) {
  // 0x2B, length, characters: "ab" -> body 0x10 0x2b 0x02 0x61 0x62, checksum 0x102b+0x0261 ^ 0x62.
  Bytes s = command(16, std::string_view("ab"));
  EXPECT_EQ(s, (Bytes{0xfa, 0xfb, 0x07, 0x10, 0x2b, 0x02, 0x61, 0x62, 0x12, 0xee}));
  Argument a = parse_argument(parse_one(s));
  EXPECT_EQ(a.kind, Argument::Kind::kString);
  EXPECT_EQ(a.text, "ab");
  // VEL2 left -1, right +1: 0xFF01 as int16 is -255, sent as magnitude 255 with 0x1B.
  Bytes v2 = command_vel2(-1, 1);
  EXPECT_EQ(Bytes(v2.begin() + 3, v2.end() - 2), (Bytes{0x20, 0x1b, 0xff, 0x00}));
  auto [l, r] = split_vel2(parse_argument(parse_one(v2)).value);
  EXPECT_EQ(l, -1);
  EXPECT_EQ(r, 1);
  auto [l2, r2] = split_vel2(parse_argument(parse_one(command_vel2(10, -20))).value);
  EXPECT_EQ(l2, 10);
  EXPECT_EQ(r2, -20);
  EXPECT_THROW(command(cmd::kVel, 70000), std::invalid_argument);
  EXPECT_THROW(command_vel2(128, 0), std::invalid_argument);
}

TEST(ArcosArguments, MalformedArgumentsAreFlagged) {
  std::uint8_t short_int[] = {0x3b, 0x01};
  EXPECT_EQ(parse_argument(Packet(cmd::kVel, short_int)).kind, Argument::Kind::kMalformed);
  std::uint8_t long_string[] = {0x2b, 0x09, 'a'};
  EXPECT_EQ(parse_argument(Packet(16, long_string)).kind, Argument::Kind::kMalformed);
  std::uint8_t bad_type[] = {0x77, 0x01, 0x00};
  EXPECT_EQ(parse_argument(Packet(cmd::kVel, bad_type)).kind, Argument::Kind::kMalformed);
}

// A hand-built SIP: x=0x1234, y=0x0010, th=-100, LVEL=-250, RVEL=300, battery 12.5 V, both
// stall bits, flags=motors on, two sonar readings, eight extras and half of a ninth.
const Bytes kSip = {0xfa, 0xfb, 39,   0x32, 0x34, 0x12, 0x10, 0x00, 0x9c, 0xff, 0x06,
                    0xff, 0x2c, 0x01, 0x7d, 0x01, 0x01, 0x00, 0x00, 0x01, 0x00, 0x00,
                    0x02, 0x01, 0xe8, 0x03, 0x05, 0xf4, 0x01, 0x00, 0x00, 0x00, 0x00,
                    0x00, 0x7e, 0x00, 0x00, 0x6a, 0xff, 0x07, 0xaa, 0xfa};

TEST(ArcosSip, DecodesHandBuiltReportAndOnlyWhatTheLengthCovers) {
  auto r = decode_motor_report(parse_one(kSip));
  ASSERT_TRUE(r);
  EXPECT_FALSE(r->moving);
  EXPECT_EQ(r->x, 0x1234);
  EXPECT_EQ(r->y, 0x0010);
  EXPECT_EQ(r->th, -100);
  EXPECT_EQ(r->vel_left, -250);
  EXPECT_EQ(r->vel_right, 300);
  EXPECT_EQ(r->battery, 125);
  EXPECT_EQ(r->stall_bumpers, kStallLeft | kStallRight);
  EXPECT_EQ(r->flags, kFlagMotorsEnabled);
  ASSERT_EQ(r->sonar.size(), 2u);
  EXPECT_EQ(r->sonar[0].number, 1);
  EXPECT_EQ(r->sonar[0].range, 1000);
  EXPECT_EQ(r->sonar[1].number, 5);
  EXPECT_EQ(r->sonar[1].range, 500);
  EXPECT_EQ(r->extras.count, 8);  // the lone byte of FAULTFLAGS is not a field
  EXPECT_EQ(r->extras.battery_x10, 126);
  EXPECT_EQ(r->extras.rotvel, -150);
}

TEST(ArcosSip, EncodesToTheHandBuiltBytes) {
  MotorReport r;
  r.x = 0x1234;
  r.y = 0x0010;
  r.th = -100;
  r.vel_left = -250;
  r.vel_right = 300;
  r.battery = 125;
  r.stall_bumpers = kStallLeft | kStallRight;
  r.flags = kFlagMotorsEnabled;
  r.sonar = {{1, 1000}, {5, 500}};
  // Without extras: the doc layout up to the sonar list; checksum by hand (python) 0x4690 for
  // the variant without sonar, checked here through the frame without sonar.
  MotorReport bare = r;
  bare.sonar.clear();
  EXPECT_EQ(encode(bare),
            (Bytes{0xfa, 0xfb, 22,   0x32, 0x34, 0x12, 0x10, 0x00, 0x9c, 0xff, 0x06, 0xff, 0x2c,
                   0x01, 0x7d, 0x01, 0x01, 0x00, 0x00, 0x01, 0x00, 0x00, 0x00, 0x46, 0x90}));
}

TEST(ArcosSip, TruncatedReportsAreRejected) {
  Packet full = parse_one(kSip);
  for (std::size_t n = 0; n < 18; ++n) {  // fixed part is 18 data bytes plus the sonar count
    Packet cut(full.id(), full.data().first(n));
    EXPECT_FALSE(decode_motor_report(cut)) << n;
  }
  // Sonar count claims 2 readings, only one present.
  Packet one_sonar(full.id(), full.data().first(18 + 3));
  EXPECT_FALSE(decode_motor_report(one_sonar));
}

TEST(ArcosSip, RoundTripWithAllExtras) {
  MotorReport r;
  r.moving = true;
  r.x = 0x7FFF;
  r.y = 0;
  r.th = 2047;
  r.vel_left = -32767;
  r.vel_right = 32767;
  r.extras.count = SipExtras::kAll;
  r.extras.rotvel = -1234;
  r.extras.temperature = -40;
  r.extras.state_of_charge = 99;
  Receiver rx;
  rx.feed(encode(r));
  auto p = rx.next();
  ASSERT_TRUE(p);
  EXPECT_EQ(p->id(), type::kSipMoving);
  auto d = decode_motor_report(*p);
  ASSERT_TRUE(d);
  EXPECT_EQ(d->x, 0x7FFF);
  EXPECT_EQ(d->th, 2047);
  EXPECT_EQ(d->vel_left, -32767);
  EXPECT_EQ(d->vel_right, 32767);
  EXPECT_EQ(d->extras.count, 12);
  EXPECT_EQ(d->extras.rotvel, -1234);
  EXPECT_EQ(d->extras.temperature, -40);
  EXPECT_EQ(d->extras.state_of_charge, 99);
}

TEST(ArcosEncoder, BothDirections) {
  const Bytes doc = {0xfa, 0xfb, 11, 0x90, 0xe8, 0x03, 0, 0, 0xfe, 0xff, 0xff, 0xff, 0x94, 0x1a};
  EXPECT_EQ(encode(EncoderPacket{1000, -2}), doc);
  auto e = decode_encoder(parse_one(doc));
  ASSERT_TRUE(e);
  EXPECT_EQ(e->left, 1000);
  EXPECT_EQ(e->right, -2);
}

TEST(ArcosConfig, RoundTripAndShortPackets) {
  ConfigPacket c;
  c.rot_vel_top = 500;
  c.trans_vel_top = 2200;
  c.rot_vel_max = 300;
  c.trans_vel_max = 1500;
  c.auto_baud = 2;
  c.ticks_mm = 128;
  c.drift_factor = -5;
  c.firmware_version = "1.9";
  Bytes b = encode(c);
  auto d = decode_config(parse_one(b));
  ASSERT_TRUE(d);
  EXPECT_EQ(d->type, "Pioneer");
  EXPECT_EQ(d->subtype, "p3dx-sh");
  EXPECT_EQ(d->rot_vel_top, 500);
  EXPECT_EQ(d->trans_vel_top, 2200);
  EXPECT_EQ(d->rot_vel_max, 300);
  EXPECT_EQ(d->trans_vel_max, 1500);
  EXPECT_EQ(d->auto_baud, 2);
  EXPECT_EQ(d->ticks_mm, 128);
  EXPECT_EQ(d->drift_factor, -5);
  EXPECT_EQ(d->firmware_version, "1.9");
  // Cut inside the mandatory part: rejected; a string without NUL: rejected.
  Packet full = parse_one(b);
  EXPECT_FALSE(decode_config(Packet(type::kConfig, full.data().first(10))));
  std::uint8_t no_nul[] = {'P', 'i', 'o'};
  EXPECT_FALSE(decode_config(Packet(type::kConfig, no_nul)));
}

TEST(ArcosUnits, PositionWrapsAt15BitsAndUnwraps) {
  EXPECT_EQ(units::pos_to_wire(0.001), 1);
  EXPECT_EQ(units::pos_to_wire(32.767), 0x7FFF);
  EXPECT_EQ(units::pos_to_wire(32.768), 0);       // 2^15 mm wraps to 0
  EXPECT_EQ(units::pos_to_wire(-0.001), 0x7FFF);  // -1 mm modulo 2^15
  EXPECT_EQ(units::pos_delta(2, 0x7FFE), 4);      // across the wrap, forward
  EXPECT_EQ(units::pos_delta(0x7FFE, 2), -4);     // across the wrap, backward
  EXPECT_EQ(units::pos_delta(100, 50), 50);
  EXPECT_EQ(units::pos_to_wire(1.0, 0.485), 2062);  // 1000 / 0.485 = 2061.86
}

TEST(ArcosUnits, AnglesSpeedsBattery) {
  EXPECT_EQ(units::angle_to_wire(std::numbers::pi / 2), 1024);
  EXPECT_EQ(units::angle_to_wire(-std::numbers::pi / 2), -1024);
  EXPECT_EQ(units::angle_to_wire(3 * std::numbers::pi / 2), -1024);  // wrapped
  EXPECT_NEAR(units::angle_from_wire(-100), -100 * 2 * std::numbers::pi / 4096, 1e-12);
  EXPECT_EQ(units::speed_mm(-0.25), -250);
  EXPECT_EQ(units::speed_deg(std::numbers::pi), 180);
  EXPECT_EQ(units::speed_mm(1e9), 32767);
  EXPECT_EQ(units::battery_to_wire(12.54), 125);
  EXPECT_EQ(units::rotvel_to_wire(units::deg_to_rad(-15.0)), -150);
}

TEST(ArcosReceiver, ResynchronisesOnGarbage) {
  Bytes s = {0x00, 0xfa, 0x13, 0xfb, 0xfa};  // 5 bytes of garbage, one a lone 0xFA
  Bytes pulse = command(cmd::kPulse);
  s.insert(s.end(), pulse.begin(), pulse.end());
  s.push_back(0x42);
  Receiver r;
  r.feed(s);
  auto p = r.next();
  ASSERT_TRUE(p);
  EXPECT_EQ(p->id(), 0);
  EXPECT_EQ(r.stats().dropped_bytes, 5u);
  EXPECT_FALSE(r.next());
  EXPECT_EQ(r.stats().dropped_bytes, 6u);  // the trailing 0x42
  r.feed(Bytes{0x00});
  EXPECT_FALSE(r.next());
  EXPECT_EQ(r.stats().dropped_bytes, 7u);
}

TEST(ArcosReceiver, SplitAndConcatenatedStreams) {
  Bytes all;
  for (int v : {250, -250, 7, 0}) {
    Bytes c = command(cmd::kVel, v);
    all.insert(all.end(), c.begin(), c.end());
  }
  Receiver r;
  std::vector<int> got;
  for (std::uint8_t b : all) {  // one byte at a time
    r.feed(std::span(&b, 1));
    while (auto p = r.next()) got.push_back(parse_argument(*p).value);
  }
  EXPECT_EQ(got, (std::vector<int>{250, -250, 7, 0}));
  Receiver r2;  // all at once
  r2.feed(all);
  got.clear();
  while (auto p = r2.next()) got.push_back(parse_argument(*p).value);
  EXPECT_EQ(got, (std::vector<int>{250, -250, 7, 0}));
  EXPECT_EQ(r2.stats().packets, 4u);
}

TEST(ArcosReceiver, CorruptedChecksumIsDroppedAndCounted) {
  Bytes bad = command(cmd::kVel, 250);
  bad[5] ^= 0x01;  // flip a data bit
  Bytes good = command(cmd::kRVel, -10);
  Bytes s = bad;
  s.insert(s.end(), good.begin(), good.end());
  Receiver r;
  r.feed(s);
  auto p = r.next();
  ASSERT_TRUE(p);
  EXPECT_EQ(p->id(), cmd::kRVel);
  EXPECT_FALSE(r.next());
  EXPECT_EQ(r.stats().bad_checksum, 1u);
  EXPECT_EQ(r.stats().dropped_bytes, bad.size());
}

TEST(ArcosReceiver, BadCountDoesNotSwallowTheNextPacket) {
  Receiver r;
  // COUNT 0xFF (over 200) and COUNT 2 (under 3) are rejected at the header.
  Bytes s = {0xfa, 0xfb, 0xff, 0xfa, 0xfb, 0x02};
  Bytes good = command(cmd::kEnable, 1);
  s.insert(s.end(), good.begin(), good.end());
  r.feed(s);
  auto p = r.next();
  ASSERT_TRUE(p);
  EXPECT_EQ(p->id(), cmd::kEnable);
  EXPECT_EQ(r.stats().bad_count, 2u);
  EXPECT_EQ(r.stats().dropped_bytes, 6u);
}

TEST(ArcosReceiver, LengthThatClaimsTooMuchRecoversThePacketInside) {
  // A corrupted COUNT (0x30) claims 48 bytes and would eat the good packet behind it; the
  // checksum fails and the hunt resumes inside.
  Bytes s = {0xfa, 0xfb, 0x30, 0x0b};
  Bytes good = command(cmd::kVel, 100);
  s.insert(s.end(), good.begin(), good.end());
  s.resize(s.size() + 48, 0x00);
  Receiver r;
  r.feed(s);
  auto p = r.next();
  ASSERT_TRUE(p);
  EXPECT_EQ(parse_argument(*p).value, 100);
  EXPECT_EQ(r.stats().bad_checksum, 1u);
}

TEST(ArcosReceiver, MaximumSizedPacket) {
  Bytes data(kMaxData, 0x11);
  Bytes f = frame(0x77, data);
  EXPECT_EQ(f.size(), kMaxFrame);
  EXPECT_EQ(f[2], 200);
  Packet p = parse_one(f);
  EXPECT_EQ(p.data().size(), kMaxData);
  Bytes too_big(kMaxData + 1, 0);
  EXPECT_THROW(frame(0x77, too_big), std::invalid_argument);
}

}  // namespace
}  // namespace tracklab::arcos
