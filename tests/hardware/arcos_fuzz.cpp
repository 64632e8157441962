// libFuzzer target: arbitrary bytes through the receiver, in arbitrary chunkings, and every
// packet it yields through each decoder. Any crash or sanitizer report is a bug.
#include <cstddef>
#include <cstdint>
#include <span>

#include "sim/hardware/arcos/packets.hpp"
#include "sim/hardware/arcos/protocol.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace tracklab::arcos;
  if (size == 0) return 0;
  // The first byte picks the chunk size, so splits at every offset get exercised.
  std::size_t chunk = 1 + data[0] % 64;
  std::span<const std::uint8_t> rest(data + 1, size - 1);
  Receiver rx;
  std::uint64_t packets = 0;
  while (!rest.empty()) {
    auto piece = rest.first(std::min(chunk, rest.size()));
    rest = rest.subspan(piece.size());
    rx.feed(piece);
    while (auto p = rx.next()) {
      ++packets;
      (void)decode_motor_report(*p);
      (void)decode_config(*p);
      (void)decode_encoder(*p);
      (void)decode_identity(*p);
      (void)parse_argument(*p);
      (void)describe_command(*p);
      (void)describe_report(*p);
      // Also decode the packet as if it had any of the report types.
      for (std::uint8_t t : {type::kSipStopped, type::kSipMoving, type::kConfig, type::kEncoder})
        (void)decode_motor_report(Packet(t, p->data())), (void)decode_config(Packet(t, p->data()));
    }
  }
  if (rx.stats().packets != packets) __builtin_trap();
  return 0;
}
