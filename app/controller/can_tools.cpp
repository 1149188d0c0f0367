// can-encode and can-decode: the AK80-9 MIT codec on the command line (issue 4).
#include <cstdio>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "cli_util.hpp"
#include "exotune/device/ak80_codec.hpp"
#include "exotune/device/can_text.hpp"
#include "firmware_profile_file.hpp"
#include "tools.hpp"

namespace exotune::controller_cli {
namespace ak80 = exotune::device::ak80;
using exotune::device::CanFrame;

namespace {

std::string ProfileList() {
  std::string s;
  for (const auto& p : ak80::kProfiles) s += (s.empty() ? "" : ", ") + std::string(p.name);
  return s;
}

// nullptr (and a message) for an unknown profile name or a bad profile file; a file's
// profile is kept in *loaded.
const ak80::FirmwareProfile* LookUpProfile(const std::string& name, const std::string& file,
                                           const char* tool,
                                           std::unique_ptr<LoadedProfile>* loaded) {
  if (!file.empty()) {
    std::string why;
    *loaded = LoadFirmwareProfile(file, &why);
    if (!*loaded) {
      std::fprintf(stderr, "%s: --firmware-profile %s\n", tool, why.c_str());
      return nullptr;
    }
    return &(*loaded)->profile;
  }
  const ak80::FirmwareProfile* p = ak80::FindProfile(name);
  if (!p) {
    std::fprintf(stderr, "%s: unknown firmware profile '%s' (known: %s)\n", tool, name.c_str(),
                 ProfileList().c_str());
  }
  return p;
}

// --profile NAME and --firmware-profile FILE, which exclude each other.
void AddProfileOptions(CLI::App& app, std::string* name, std::string* file) {
  auto* by_name = app.add_option("--profile", *name, "firmware profile (" + ProfileList() + ")");
  app.add_option("--firmware-profile", *file,
                 "firmware profile from a JSON file (device/README.md)")
      ->excludes(by_name);
}

bool InRange(double x, ak80::Range r) { return x >= r.min && x <= r.max; }

}  // namespace

int RunCanEncode(int argc, char** argv) {
  CLI::App app{"Pack one AK80-9 MIT-mode command; print it as cansend's IDHEX#DATAHEX.",
               "can-encode"};
  std::string id_s, p_s, v_s, kp_s, kd_s, t_s, profile_name{ak80::DefaultProfile().name};
  std::string profile_file;
  bool clamp = false;
  app.add_option("--id", id_s, "motor CAN ID, 1..255 (decimal or 0x..)")->required();
  app.add_option("--p", p_s, "position [rad]")->required();
  app.add_option("--v", v_s, "velocity [rad/s]")->required();
  app.add_option("--kp", kp_s, "stiffness [N*m/rad]")->required();
  app.add_option("--kd", kd_s, "damping [N*m*s/rad]")->required();
  app.add_option("--t", t_s, "feed-forward torque [N*m]")->required();
  AddProfileOptions(app, &profile_name, &profile_file);
  app.add_flag("--clamp", clamp, "clamp out-of-range values to the profile (default: refuse them)");
  if (const int rc = ParseOrExit(app, argc, argv); rc >= 0) return rc;

  std::unique_ptr<LoadedProfile> loaded;
  const ak80::FirmwareProfile* profile =
      LookUpProfile(profile_name, profile_file, "can-encode", &loaded);
  if (!profile) return 2;
  std::string why;
  long id = 0;
  if (!ParseInt(id_s, &id, &why)) {
    std::fprintf(stderr, "can-encode: --id: %s\n", why.c_str());
    return 2;
  }
  if (id < ak80::kMinMotorId || id > ak80::kMaxMotorId) {
    std::fprintf(stderr, "can-encode: --id %ld outside 1..255\n", id);
    return 2;
  }
  ak80::MitCommand c;
  struct Arg {
    const char* flag;
    const std::string* text;
    double* value;
    ak80::Range range;
  };
  const Arg args[] = {{"--p", &p_s, &c.position_rad, profile->position_rad},
                      {"--v", &v_s, &c.velocity_rad_s, profile->velocity_rad_s},
                      {"--kp", &kp_s, &c.kp, profile->kp},
                      {"--kd", &kd_s, &c.kd, profile->kd},
                      {"--t", &t_s, &c.torque_Nm, profile->torque_Nm}};
  for (const Arg& a : args) {
    if (!ParseFinite(*a.text, a.value, &why)) {
      std::fprintf(stderr, "can-encode: %s: %s\n", a.flag, why.c_str());
      return 2;
    }
    if (!InRange(*a.value, a.range)) {
      std::fprintf(stderr, "can-encode: %s %g outside [%g, %g] of profile %s%s\n", a.flag, *a.value,
                   a.range.min, a.range.max, std::string(profile->name).c_str(),
                   clamp ? ": clamped" : " (use --clamp to clamp)");
      if (!clamp) return 2;
    }
  }
  const ak80::EncodeResult r = ak80::EncodeCommand(*profile, static_cast<int>(id), c);
  if (!r.ok()) {
    std::fprintf(stderr, "can-encode: %s\n", std::string(ak80::ToString(r.error)).c_str());
    return 2;
  }
  std::printf("%s\n", device::FormatCansend(r.frame).c_str());
  return 0;
}

namespace {

nlohmann::ordered_json Rejected(const std::string& why) { return {{"rejected", why}}; }

// One decoded line as JSON (the schema) and as a human-readable line.
struct Decoded {
  nlohmann::ordered_json json;
  std::string text;
  bool ok = false;
};

std::string Fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

Decoded DecodeLine(const std::string& line, bool as_reply, const ak80::FirmwareProfile& profile) {
  Decoded d;
  const device::ParsedCanLine parsed = device::ParseCanLine(line);
  if (!parsed.ok()) {
    d.json = Rejected(parsed.error);
    d.text = "rejected: " + parsed.error;
    return d;
  }
  const CanFrame& f = parsed.frame;
  const std::string id = device::FormatCansend(f).substr(0, f.extended ? 8 : 3);
  if (const auto s = ak80::ClassifySpecial(f)) {
    d.json = {{"can_id", f.id},
              {"kind", "special"},
              {"motor_id", f.id},
              {"special", std::string(ak80::ToString(*s))}};
    d.text = id + " special motor " + std::to_string(f.id) + ": " + std::string(ak80::ToString(*s));
    d.ok = true;
    return d;
  }
  if (as_reply) {
    ak80::MitReply r;
    const ak80::DecodeError e = ak80::DecodeReply(profile, f, &r);
    if (e != ak80::DecodeError::kNone) {
      d.json = Rejected(std::string(ak80::ToString(e)));
      d.text = id + " rejected: " + std::string(ak80::ToString(e));
      return d;
    }
    d.json = {{"can_id", f.id},
              {"kind", "mit_reply"},
              {"motor_id", r.motor_id},
              {"position_rad", r.position_rad},
              {"velocity_rad_s", r.velocity_rad_s},
              {"torque_Nm", r.torque_Nm},
              {"temperature_C", nullptr},
              {"error_code", nullptr}};
    d.text = id + " mit_reply motor " + std::to_string(r.motor_id) +
             ": p=" + Fmt("%.6f", r.position_rad) + " rad v=" + Fmt("%.6f", r.velocity_rad_s) +
             " rad/s t=" + Fmt("%.6f", r.torque_Nm) + " N*m";
    if (r.temperature_C) {
      d.json["temperature_C"] = *r.temperature_C;
      d.json["error_code"] = *r.error_code;
      d.text += " temp=" + Fmt("%.0f", *r.temperature_C) +
                " C error=" + std::to_string(*r.error_code) + " (" +
                std::string(ak80::ErrorCodeName(profile, *r.error_code)) + ")";
    }
    d.ok = true;
    return d;
  }
  int motor_id = 0;
  ak80::MitCommand c;
  const ak80::DecodeError e = ak80::DecodeCommand(profile, f, &motor_id, &c);
  if (e != ak80::DecodeError::kNone) {
    // A command's length is fixed by the MIT frame, not by the profile.
    const std::string why =
        e == ak80::DecodeError::kBadLength
            ? "data length " + std::to_string(f.dlc) + ": an MIT command has 8 bytes"
            : std::string(ak80::ToString(e));
    d.json = Rejected(why);
    d.text = id + " rejected: " + why;
    return d;
  }
  d.json = {{"can_id", f.id},
            {"kind", "mit_command"},
            {"motor_id", motor_id},
            {"position_rad", c.position_rad},
            {"velocity_rad_s", c.velocity_rad_s},
            {"kp", c.kp},
            {"kd", c.kd},
            {"torque_Nm", c.torque_Nm}};
  d.text = id + " mit_command motor " + std::to_string(motor_id) +
           ": p=" + Fmt("%.6f", c.position_rad) + " rad v=" + Fmt("%.6f", c.velocity_rad_s) +
           " rad/s kp=" + Fmt("%.3f", c.kp) + " kd=" + Fmt("%.4f", c.kd) +
           " t=" + Fmt("%.6f", c.torque_Nm) + " N*m";
  d.ok = true;
  return d;
}

}  // namespace

int RunCanDecode(int argc, char** argv) {
  CLI::App app{"Decode candump lines from stdin as AK80-9 MIT replies or commands.", "can-decode"};
  std::string as, profile_name{ak80::DefaultProfile().name}, profile_file;
  bool json = false;
  app.add_option("--as", as, "how to read the frames: reply or command")
      ->required()
      ->check(CLI::IsMember({"reply", "command"}));
  AddProfileOptions(app, &profile_name, &profile_file);
  app.add_flag("--json", json, "one JSON object per line");
  if (const int rc = ParseOrExit(app, argc, argv); rc >= 0) return rc;
  std::unique_ptr<LoadedProfile> loaded;
  const ak80::FirmwareProfile* profile =
      LookUpProfile(profile_name, profile_file, "can-decode", &loaded);
  if (!profile) return 2;

  bool all_ok = true;
  std::string line;
  while (std::getline(std::cin, line)) {
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;  // blank or comment
    const Decoded d = DecodeLine(line, as == "reply", *profile);
    all_ok = all_ok && d.ok;
    std::fputs(((json ? d.json.dump() : d.text) + "\n").c_str(), stdout);
  }
  if (std::cin.bad()) {
    std::fprintf(stderr, "can-decode: error reading stdin\n");
    return 1;
  }
  return all_ok ? 0 : 2;
}

}  // namespace exotune::controller_cli
