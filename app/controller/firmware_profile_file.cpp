#include "firmware_profile_file.hpp"

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

namespace exotune::controller_cli {
namespace ak80 = device::ak80;
using nlohmann::json;

namespace {

// A problem with one field; the message names it.
struct FieldError : std::runtime_error {
  FieldError(const std::string& field, const std::string& what)
      : std::runtime_error(field + ": " + what) {}
};

std::string Num(double v) {
  std::ostringstream o;
  o << v;
  return o.str();
}

const json& Field(const json& j, const char* name) {
  const auto it = j.find(name);
  if (it == j.end()) throw FieldError(name, "missing");
  return *it;
}

// A finite JSON number. (JSON has no NaN or infinity; a huge literal such as 1e999
// parses as infinity, and is refused here.)
double Finite(const json& v, const std::string& field) {
  if (!v.is_number()) throw FieldError(field, "must be a number, not " + v.dump());
  const double x = v.get<double>();
  if (!std::isfinite(x)) throw FieldError(field, "must be a finite number");
  return x;
}

// [min, max] with min < max, inside [-limit, limit]; `zero`: min < 0 < max (a signed
// quantity whose zero the daemon sends), else 0 <= min (a gain).
ak80::Range RangeField(const json& j, const char* name, double limit, bool zero) {
  const json& v = Field(j, name);
  if (!v.is_array() || v.size() != 2) throw FieldError(name, "must be [min, max]");
  const ak80::Range r{Finite(v[0], std::string(name) + " min"),
                      Finite(v[1], std::string(name) + " max")};
  if (!(r.min < r.max))
    throw FieldError(name, "min " + Num(r.min) + " is not below max " + Num(r.max));
  if (r.min < -limit || r.max > limit)
    throw FieldError(name, "[" + Num(r.min) + ", " + Num(r.max) + "] is outside [" + Num(-limit) +
                               ", " + Num(limit) + "]");
  if (zero && !(r.min < 0.0 && r.max > 0.0))
    throw FieldError(name, "must include zero (min < 0 < max)");
  if (!zero && r.min < 0.0) throw FieldError(name, "min must be >= 0 (a gain)");
  return r;
}

std::string Text(const json& j, const char* name) {
  const json& v = Field(j, name);
  if (!v.is_string()) throw FieldError(name, "must be a string");
  return v.get<std::string>();
}

std::unique_ptr<LoadedProfile> Build(const json& j) {
  if (!j.is_object()) throw std::runtime_error("must be a JSON object");
  static constexpr const char* kKnown[] = {
      "name", "doc",     "position_rad",         "velocity_rad_s", "torque_Nm", "kp",
      "kd",   "scaling", "temperature_offset_C", "reply_lengths",  "reply_id",  "error_codes"};
  for (const auto& [key, value] : j.items()) {
    bool known = false;
    for (const char* k : kKnown) known = known || key == k;
    if (!known) throw FieldError(key, "unknown field");
  }
  auto p = std::make_unique<LoadedProfile>();
  p->name = Text(j, "name");
  if (p->name.empty() || p->name.size() > 64) throw FieldError("name", "must be 1-64 characters");
  for (char c : p->name) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '.' || c == '_' || c == '-';
    if (!ok) throw FieldError("name", "only [A-Za-z0-9._-]");
  }
  if (j.contains("doc")) p->doc = Text(j, "doc");
  ak80::FirmwareProfile& f = p->profile;
  f.position_rad = RangeField(j, "position_rad", 100.0, true);
  f.velocity_rad_s = RangeField(j, "velocity_rad_s", 1000.0, true);
  f.torque_Nm = RangeField(j, "torque_Nm", 100.0, true);
  f.kp = RangeField(j, "kp", 5000.0, false);
  f.kd = RangeField(j, "kd", 100.0, false);
  const std::string scaling = Text(j, "scaling");
  if (scaling == "katz") {
    f.scaling = ak80::Scaling::kKatz;
  } else if (scaling == "tmcc") {
    f.scaling = ak80::Scaling::kTmcc;
  } else {
    throw FieldError("scaling", "'" + scaling + "' is not katz or tmcc");
  }
  const double offset = Finite(Field(j, "temperature_offset_C"), "temperature_offset_C");
  if (offset == 0.0) {
    f.temperature = ak80::TemperatureEncoding::kRaw;
  } else if (offset == -40.0) {
    f.temperature = ak80::TemperatureEncoding::kMinus40;
  } else {
    throw FieldError("temperature_offset_C", Num(offset) + " is not 0 (raw byte) or -40");
  }
  const json& len = Field(j, "reply_lengths");
  if (!len.is_array() || len.empty() || len.size() > 2)
    throw FieldError("reply_lengths", "must be [6], [8] or [6, 8]");
  bool six = false, eight = false;
  for (const json& l : len) {
    const double n = Finite(l, "reply_lengths");
    if (n == 6.0 && !six) {
      six = true;
    } else if (n == 8.0 && !eight) {
      eight = true;
    } else {
      throw FieldError("reply_lengths", "must be [6], [8] or [6, 8], not " + len.dump());
    }
  }
  f.reply_length = six && eight ? ak80::ReplyLength::kSixOrEight
                   : six        ? ak80::ReplyLength::kSixOnly
                                : ak80::ReplyLength::kEightOnly;
  const json& id = Field(j, "reply_id");
  f.reply_fixed_id = 0;
  if (id.is_string() && id.get<std::string>() == "any") {
    f.reply_id = ak80::ReplyIdMatch::kAny;
  } else if (id.is_string() && id.get<std::string>() == "motor_id") {
    f.reply_id = ak80::ReplyIdMatch::kMotorId;
  } else if (id.is_number()) {
    const double v = Finite(id, "reply_id");
    if (!(v >= 0.0 && v <= 0x7FF && v == std::floor(v)))
      throw FieldError("reply_id", Num(v) + " is not a standard CAN ID (0..2047)");
    f.reply_id = ak80::ReplyIdMatch::kFixed;
    f.reply_fixed_id = static_cast<std::uint32_t>(v);
  } else {
    throw FieldError("reply_id", "must be \"any\", \"motor_id\" or a CAN ID 0..2047");
  }
  const std::string errors = Text(j, "error_codes");
  if (errors == "man108") {
    f.error_codes = ak80::ErrorCodeList::kMan108;
  } else if (errors == "man1015") {
    f.error_codes = ak80::ErrorCodeList::kMan1015;
  } else {
    throw FieldError("error_codes", "'" + errors + "' is not man108 or man1015");
  }
  f.name = p->name;
  f.doc = p->doc;
  return p;
}

// The key whose value contains text position `pos` (the last `"key":` before it), or "".
std::string KeyBefore(const std::string& text, std::size_t pos) {
  if (pos == std::string::npos || pos > text.size()) return "";
  const std::size_t colon = text.rfind(':', pos);
  if (colon == std::string::npos) return "";
  const std::size_t end = text.rfind('"', colon);
  if (end == std::string::npos || end == 0) return "";
  const std::size_t begin = text.rfind('"', end - 1);
  if (begin == std::string::npos) return "";
  return text.substr(begin + 1, end - begin - 1);
}

}  // namespace

std::unique_ptr<LoadedProfile> ParseFirmwareProfile(const std::string& text,
                                                    const std::string& where, std::string* error) {
  try {
    return Build(json::parse(text));
  } catch (const json::parse_error& e) {
    // NaN, Infinity and other non-JSON literals end up here: name the field they are in.
    const std::string key = KeyBefore(text, e.byte > 0 ? e.byte - 1 : 0);
    *error = where + ": " + (key.empty() ? "" : key + ": ") + "not valid JSON (" + e.what() +
             "; a number must be a finite JSON number)";
  } catch (const json::out_of_range& e) {
    // A literal too large for a double (1e999): not finite.
    const std::string what = e.what();
    const std::size_t q = what.find('\'');
    const std::size_t q2 = q == std::string::npos ? q : what.find('\'', q + 1);
    const std::string lit = q2 == std::string::npos ? "" : what.substr(q + 1, q2 - q - 1);
    const std::string key = lit.empty() ? "" : KeyBefore(text, text.find(lit));
    *error =
        where + ": " + (key.empty() ? "" : key + ": ") + "'" + lit + "' is not a finite number";
  } catch (const std::exception& e) {
    *error = where + ": " + e.what();
  }
  return nullptr;
}

std::unique_ptr<LoadedProfile> LoadFirmwareProfile(const std::string& path, std::string* error) {
  std::ifstream in(path);
  if (!in) {
    *error = path + ": cannot be read";
    return nullptr;
  }
  std::ostringstream text;
  text << in.rdbuf();
  return ParseFirmwareProfile(text.str(), path, error);
}

}  // namespace exotune::controller_cli
