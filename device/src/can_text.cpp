#include "exotune/device/can_text.hpp"

#include <cctype>
#include <cstdio>
#include <vector>

namespace exotune::device {
namespace {

int HexDigit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

bool ParseHexU32(std::string_view s, std::uint32_t* out) {
  if (s.empty() || s.size() > 8) return false;
  std::uint32_t v = 0;
  for (const char c : s) {
    const int d = HexDigit(c);
    if (d < 0) return false;
    v = (v << 4) | static_cast<std::uint32_t>(d);
  }
  *out = v;
  return true;
}

// Sets id/extended from a 3- or 8-digit hex ID; returns an error or "".
std::string ParseId(std::string_view s, CanFrame* f) {
  std::uint32_t id = 0;
  if (!ParseHexU32(s, &id)) return "bad CAN ID '" + std::string(s) + "'";
  if (s.size() == 3) {
    if (id > CanFrame::kMaxStandardId) return "standard CAN ID above 7FF";
    f->extended = false;
  } else if (s.size() == 8) {
    if (id > CanFrame::kMaxExtendedId) return "extended CAN ID above 1FFFFFFF";
    f->extended = true;
  } else {
    return "CAN ID must have 3 (standard) or 8 (extended) hex digits";
  }
  f->id = id;
  return "";
}

std::vector<std::string_view> Split(std::string_view s) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < s.size()) {
    while (i < s.size() && std::isspace(static_cast<unsigned char>(s[i]))) ++i;
    const std::size_t start = i;
    while (i < s.size() && !std::isspace(static_cast<unsigned char>(s[i]))) ++i;
    if (i > start) out.push_back(s.substr(start, i - start));
  }
  return out;
}

ParsedCanLine Fail(std::string why) {
  ParsedCanLine r;
  r.error = std::move(why);
  return r;
}

ParsedCanLine ParseCansend(std::string_view tok) {
  ParsedCanLine r;
  const std::size_t hash = tok.find('#');
  std::string err = ParseId(tok.substr(0, hash), &r.frame);
  if (!err.empty()) return Fail(err);
  std::string_view data = tok.substr(hash + 1);
  if (!data.empty() && data[0] == '#') return Fail("CAN FD frames are not supported");
  if (!data.empty() && (data[0] == 'R' || data[0] == 'r')) {
    // `#R` or `#R{len}` (can-utils: a remote frame with a data length code).
    r.frame.rtr = true;
    if (data.size() == 2 && data[1] >= '0' && data[1] <= '8') {
      r.frame.dlc = static_cast<std::uint8_t>(data[1] - '0');
    } else if (data.size() != 1) {
      return Fail("bad remote frame length '" + std::string(data) + "'");
    }
    return r;
  }
  std::size_t n = 0;
  for (std::size_t i = 0; i < data.size();) {
    if (data[i] == '.') {  // cansend allows dots between bytes
      ++i;
      continue;
    }
    if (i + 1 >= data.size()) return Fail("odd number of hex digits in the data");
    const int hi = HexDigit(data[i]);
    const int lo = HexDigit(data[i + 1]);
    if (hi < 0 || lo < 0) return Fail("bad hex data '" + std::string(data) + "'");
    if (n >= 8) return Fail("more than 8 data bytes");
    r.frame.data[n++] = static_cast<std::uint8_t>(hi * 16 + lo);
    i += 2;
  }
  r.frame.dlc = static_cast<std::uint8_t>(n);
  return r;
}

}  // namespace

std::string FormatCansend(const CanFrame& f) {
  char buf[40];
  int n = f.extended ? std::snprintf(buf, sizeof buf, "%08X#", f.id & CanFrame::kMaxExtendedId)
                     : std::snprintf(buf, sizeof buf, "%03X#", f.id & CanFrame::kMaxStandardId);
  std::string s(buf, static_cast<std::size_t>(n));
  if (f.rtr) return f.dlc == 0 ? s + "R" : s + "R" + std::to_string(f.dlc > 8 ? 8 : f.dlc);
  for (std::size_t i = 0; i < f.dlc && i < 8; ++i) {
    std::snprintf(buf, sizeof buf, "%02X", f.data[i]);
    s += buf;
  }
  return s;
}

ParsedCanLine ParseCanLine(std::string_view line) {
  std::vector<std::string_view> tok = Split(line);
  std::size_t i = 0;
  if (i < tok.size() && tok[i].front() == '(') ++i;  // timestamp
  if (i >= tok.size()) return Fail("empty line");
  // cansend syntax, possibly after an interface name.
  for (std::size_t k = i; k < tok.size() && k < i + 2; ++k) {
    if (tok[k].find('#') != std::string_view::npos) {
      if (k + 1 != tok.size()) return Fail("unexpected text after the frame");
      return ParseCansend(tok[k]);
    }
  }
  // candump syntax: [iface] ID [N] bytes...
  std::size_t lb = i;
  while (lb < tok.size() && !(tok[lb].size() >= 3 && tok[lb].front() == '[')) ++lb;
  if (lb >= tok.size() || lb == i || lb > i + 2) return Fail("not a CAN frame line");
  ParsedCanLine r;
  std::string err = ParseId(tok[lb - 1], &r.frame);
  if (!err.empty()) return Fail(err);
  const std::string_view len = tok[lb];
  if (len.size() != 3 || len.back() != ']' || len[1] < '0' || len[1] > '8') {
    return Fail("bad data length '" + std::string(len) + "'");
  }
  const std::size_t dlc = static_cast<std::size_t>(len[1] - '0');
  if (lb + 1 < tok.size() && tok[lb + 1] == "remote") {
    r.frame.rtr = true;
    r.frame.dlc = static_cast<std::uint8_t>(dlc);
    return r;
  }
  if (tok.size() - (lb + 1) < dlc) return Fail("fewer data bytes than the length says");
  for (std::size_t b = 0; b < dlc; ++b) {
    const std::string_view h = tok[lb + 1 + b];
    if (h.size() != 2 || HexDigit(h[0]) < 0 || HexDigit(h[1]) < 0) {
      return Fail("bad data byte '" + std::string(h) + "'");
    }
    r.frame.data[b] = static_cast<std::uint8_t>(HexDigit(h[0]) * 16 + HexDigit(h[1]));
  }
  // candump -a appends an ASCII column in quotes; anything else is an error.
  if (tok.size() > lb + 1 + dlc && tok[lb + 1 + dlc].front() != '\'') {
    return Fail("more data bytes than the length says");
  }
  r.frame.dlc = static_cast<std::uint8_t>(dlc);
  return r;
}

}  // namespace exotune::device
