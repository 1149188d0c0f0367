// exotune_e2e_check: after the end-to-end session (e2e_session.sh), read the database
// with the storage library and the device's command log (exotune-controller
// --command-log), and check that both hold exactly what session.txt did, and agree.
//
//   exotune_e2e_check --db FILE --device-log FILE --participant CODE
//
// Prints one line per check; exit 0 when all hold, 1 otherwise.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exotune/controller/params.hpp>
#include <exotune/storage/store.hpp>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace {

using namespace exotune;
using controller::ParamId;

int failures = 0;

void Check(bool ok, const std::string& what) {
  std::printf("%s %s\n", ok ? "ok  " : "FAIL", what.c_str());
  if (!ok) ++failures;
}

bool Near(double a, double b) { return std::fabs(a - b) < 1e-9; }

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"exotune_e2e_check: the end-to-end session's records"};
  std::string db, device_log, code;
  app.add_option("--db", db)->required();
  app.add_option("--device-log", device_log)->required();
  app.add_option("--participant", code)->required();
  CLI11_PARSE(app, argc, argv);

  // --- the device's account: every ack it sent ---
  std::vector<nlohmann::json> acks;
  {
    std::ifstream in(device_log);
    Check(static_cast<bool>(in), "device command log " + device_log + " exists");
    for (std::string line; std::getline(in, line);)
      if (!line.empty()) acks.push_back(nlohmann::json::parse(line));
  }
  auto count = [&](const char* kind, bool accepted) {
    int n = 0;
    for (const auto& a : acks)
      if (a["kind"] == kind && (a["result"] != "rejected") == accepted && !a["duplicate"]) ++n;
    return n;
  };
  std::vector<std::uint64_t> device_versions;
  for (const auto& a : acks)
    if (a["kind"] == "set_params" && a["result"] != "rejected")
      device_versions.push_back(a["params_version"].get<std::uint64_t>());
  Check(count("set_participant", true) >= 1, "device: the participant was set");
  Check(count("calibrate", true) == 1, "device: the IMUs calibrated once");
  Check(count("start", true) == 1, "device: assistance started once");
  Check(count("set_loa", true) >= 1, "device: LoA targets accepted (the auto-ramp)");
  Check(count("set_params", true) == 3, "device: 3 parameter sets applied (apply, apply, revert)");
  Check(count("set_params", false) == 0, "device: no parameter set refused");
  Check(device_versions == std::vector<std::uint64_t>{2, 3, 4},
        "device: the sets became versions 2, 3, 4 in order");
  Check(count("estop", true) == 1, "device: one e-stop");
  Check(count("clear_fault", true) == 1, "device: the stop released once");
  for (const auto& a : acks)
    if (a["duplicate"]) Check(false, "device: no command was answered as a duplicate");

  // --- the database ---
  storage::Store s = storage::Store::Open(db);
  Check(s.Check(storage::IntegrityCheck::kFull).ok, "database passes its integrity check");
  const auto people = s.ListParticipants();
  Check(people.size() == 1, "database: exactly one participant");
  const auto p = s.FindParticipant(code);
  Check(p.has_value(), "database: participant " + code);
  if (!p) return 1;
  Check(Near(p->body_mass_kg, 82.5), "participant body mass 82.5 kg");
  Check(p->height_m && Near(*p->height_m, 1.81), "participant height 1.81 m");

  const auto versions = s.ListProfiles(code);
  Check(versions.size() == 3, "database: 3 profile versions");
  if (versions.size() == 3) {
    const auto v1 = s.LoadProfile(code, 1), v2 = s.LoadProfile(code, 2),
               v3 = s.LoadProfile(code, 3);
    Check(Near(v1.params[ParamId::kGaitKExtLeft], 1.6) &&
              Near(v1.params[ParamId::kGaitKExtRight], 1.6) &&
              Near(v1.params[ParamId::kGaitPhiFlex], -0.5),
          "v1: gait.k_ext 1.6 (both sides, locked) and gait.phi_flex -0.5");
    int other = 0;
    for (std::size_t i = 0; i < controller::kParamCount; ++i) {
      const auto id = static_cast<ParamId>(i);
      if (id == ParamId::kGaitKExtLeft || id == ParamId::kGaitKExtRight) continue;
      if (v1.params.values[i] != v2.params.values[i]) ++other;
    }
    Check(other == 0, "v2 differs from v1 in gait.k_ext only");
    Check(v1.meta.feedback_note.find("pulls too little in extension") != std::string::npos,
          "v1 keeps the participant's feedback");
    Check(Near(v2.params[ParamId::kGaitKExtLeft], 2.0), "v2: gait.k_ext.left 2.0");
    Check(v2.meta.feedback_note == "now too strong", "v2 keeps its feedback");
    Check(v3.params == v1.params, "v3 (the revert) has v1's values");
    Check(v2.meta.parent_version == 1 && v3.meta.parent_version == 2,
          "the versions form one chain");
    Check(v3.meta.active, "v3 is the active version");
  }

  const auto sessions = s.ListSessions(code);
  Check(sessions.size() == 1, "database: one session");
  if (sessions.empty()) return 1;
  const auto& se = sessions[0];
  Check(se.device_id == "e2e-exo", "session device id e2e-exo (got '" + se.device_id + "')");
  Check(se.ended_us.has_value(), "session ended");
  int applies = 0, acks_ok = 0, acks_bad = 0, estops = 0, loa = 0;
  for (const auto& e : s.ListEvents(se.id)) {
    const auto& data = e.event.data;
    if (std::holds_alternative<storage::ParamApply>(data)) ++applies;
    if (const auto* a = std::get_if<storage::ParamAck>(&data))
      (a->result == storage::AckResult::kAccepted ? acks_ok : acks_bad)++;
    if (std::holds_alternative<storage::Estop>(data)) ++estops;
    if (std::holds_alternative<storage::LoaChange>(data)) ++loa;
  }
  Check(applies == 3, "events: 3 parameter applies (got " + std::to_string(applies) + ")");
  Check(acks_ok == 3 && acks_bad == 0, "events: 3 accepted acks, none refused (got " +
                                           std::to_string(acks_ok) + "/" +
                                           std::to_string(acks_bad) + ")");
  Check(acks_ok == count("set_params", true), "events and device agree on the applies");
  Check(estops == 1, "events: one e-stop (got " + std::to_string(estops) + ")");
  Check(estops == count("estop", true), "events and device agree on the e-stop");
  Check(loa >= 2, "events: LoA changes (start, auto-ramp) (got " + std::to_string(loa) + ")");
  // The session's telemetry is recorded (250 Hz, both sides): at least the seconds of
  // the auto-ramp, in order.
  std::int64_t samples = 0;
  std::vector<storage::TelemetrySample> tel;
  for (const auto& r : s.ListRecordings(se.id)) {
    samples += r.sample_count;
    s.ReadRecording(r.id, [&](std::span<const storage::TelemetrySample> chunk) {
      tel.insert(tel.end(), chunk.begin(), chunk.end());
    });
  }
  Check(samples >= 250 * 5,
        "telemetry recorded: " + std::to_string(samples) + " samples (>= 5 s at 250 Hz)");
  bool ordered = !tel.empty();
  double peak = 0.0;
  for (std::size_t i = 0; i < tel.size(); ++i) {
    if (i && tel[i].t_us <= tel[i - 1].t_us) ordered = false;
    for (const auto& side : tel[i].side)  // the auto-ramp holds on either side's peak
      peak = std::max(peak, -static_cast<double>(side.tau_cmd_Nm));
  }
  Check(ordered, "recorded samples are in time order");
  Check(peak >= 10.0, "the recording holds the auto-ramp's torque (peak extension " +
                          std::to_string(peak) + " N·m)");
  std::printf("%d failure(s)\n", failures);
  return failures ? 1 : 0;
}
