// libFuzzer target: the MIP streaming parser. Input bytes are fed in chunks whose sizes
// come from the input itself. Properties: every input byte is accounted for exactly once
// (in a packet or in a rejected stretch), every packet passes field validation, and the
// result does not depend on how the bytes were split.
#include <cstdint>
#include <vector>

#include "exotune/device/mip_codec.hpp"

namespace mip = exotune::device::mip;

namespace {
void Check(bool ok) {
  if (!ok) __builtin_trap();
}

struct Outcome {
  std::size_t packet_bytes = 0, skipped = 0, packets = 0;
};

Outcome Run(const std::uint8_t* data, std::size_t size, std::size_t chunk_seed) {
  mip::Parser parser;
  Outcome o;
  mip::Event ev;
  auto drain = [&] {
    while (parser.Poll(&ev, 0)) {
      if (ev.kind == mip::Event::Kind::kPacket) {
        mip::Fields fields;
        Check(mip::SplitFields(ev.packet, &fields) == mip::FieldError::kNone);
        mip::ImuData d;
        mip::ExtractImuData(ev.packet, &d);
        for (std::size_t i = 0; i < fields.count; ++i) {
          if (const mip::FieldSpec* s =
                  mip::FindFieldSpec(ev.packet.descriptor_set, fields.field[i].descriptor)) {
            double v[8];
            Check(mip::DecodeValues(*s, fields.field[i].data, v) == s->layout.size());
          }
        }
        o.packet_bytes += ev.packet.payload_len + 6u;
        ++o.packets;
      } else {
        Check(ev.skipped_bytes > 0);
        o.skipped += ev.skipped_bytes;
      }
    }
  };
  std::size_t i = 0, k = chunk_seed;
  while (i < size) {
    k = k * 1103515245u + 12345u;
    const std::size_t n = std::min<std::size_t>(1 + (k >> 16) % 300, size - i);
    std::size_t fed = 0;
    while (fed < n) {
      fed += parser.Feed({data + i + fed, n - fed}, 0);
      drain();
    }
    i += n;
  }
  parser.Finish();
  drain();
  Check(parser.buffered() == 0);
  Check(o.packet_bytes + o.skipped == size);
  return o;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const Outcome a = Run(data, size, 1);
  const Outcome b = Run(data, size, size + 7);
  Check(a.packets == b.packets && a.skipped == b.skipped);
  return 0;
}
