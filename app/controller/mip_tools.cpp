// mip-decode: the MIP streaming parser on the command line (issue 4).
#include <array>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>

#include "cli_util.hpp"
#include "exotune/device/mip_codec.hpp"
#include "tools.hpp"

namespace exotune::controller_cli {
namespace mip = exotune::device::mip;

namespace {

void PrintPacket(const mip::Packet& p, bool json) {
  mip::Fields fields;
  mip::SplitFields(p, &fields);  // the parser validated them already
  nlohmann::ordered_json jf = nlohmann::ordered_json::array();
  char head[64];
  std::snprintf(head, sizeof head, "packet set 0x%02X, %zu field(s):", p.descriptor_set,
                fields.count);
  std::string text = head;
  for (std::size_t i = 0; i < fields.count; ++i) {
    const mip::FieldView& f = fields.field[i];
    const mip::FieldSpec* spec = mip::FindFieldSpec(p.descriptor_set, f.descriptor);
    nlohmann::ordered_json values = nlohmann::ordered_json::array();
    std::array<double, 8> v{};
    const std::size_t n = spec ? mip::DecodeValues(*spec, f.data, v) : 0;
    if (spec && n > 0) {
      for (std::size_t k = 0; k < n; ++k) values.push_back(v[k]);
    } else {
      for (const std::uint8_t b : f.data) values.push_back(b);  // unknown: raw bytes
    }
    const std::string name = spec ? std::string(spec->name) : "unknown";
    jf.push_back({{"descriptor", f.descriptor}, {"name", name}, {"values", values}});
    char d[16];
    std::snprintf(d, sizeof d, " 0x%02X ", f.descriptor);
    text +=
        std::string(d) + name + " " + values.dump() + (spec ? " " + std::string(spec->units) : "");
    if (i + 1 < fields.count) text += ";";
  }
  if (json) {
    const nlohmann::ordered_json o = {{"descriptor_set", p.descriptor_set}, {"fields", jf}};
    std::puts(o.dump().c_str());
  } else {
    std::puts(text.c_str());
  }
}

void PrintRejected(const mip::Event& ev, bool json) {
  if (json) {
    const nlohmann::ordered_json o = {{"rejected", std::string(mip::ToString(ev.reason))},
                                      {"skipped_bytes", ev.skipped_bytes}};
    std::puts(o.dump().c_str());
  } else {
    std::printf("rejected: %s, %zu byte(s) skipped\n",
                std::string(mip::ToString(ev.reason)).c_str(), ev.skipped_bytes);
  }
}

}  // namespace

int RunMipDecode(int argc, char** argv) {
  CLI::App app{
      "Decode raw MicroStrain MIP bytes from stdin: one line per valid packet and "
      "one per rejected stretch of bytes.",
      "mip-decode"};
  bool json = false;
  app.add_flag("--json", json, "one JSON object per line");
  if (const int rc = ParseOrExit(app, argc, argv); rc >= 0) return rc;

  // No clock: stdin is a capture, so the per-packet timeout never fires.
  mip::Parser parser;
  mip::Event ev;
  bool all_ok = true;
  auto drain = [&] {
    while (parser.Poll(&ev, 0)) {
      if (ev.kind == mip::Event::Kind::kPacket) {
        PrintPacket(ev.packet, json);
      } else {
        all_ok = false;
        PrintRejected(ev, json);
      }
    }
  };
  std::array<std::uint8_t, 4096> buf{};
  for (;;) {
    const std::size_t n = std::fread(buf.data(), 1, buf.size(), stdin);
    for (std::size_t fed = 0; fed < n;) {
      fed += parser.Feed({buf.data() + fed, n - fed}, 0);
      drain();
    }
    if (n < buf.size()) break;
  }
  if (std::ferror(stdin)) {
    std::fprintf(stderr, "mip-decode: error reading stdin\n");
    return 1;
  }
  parser.Finish();
  drain();
  return all_ok ? 0 : 2;
}

}  // namespace exotune::controller_cli
