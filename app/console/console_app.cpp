// [SECTION] index: labels | auto-ramp | construction | update | intents | acks | preview | queries
#include "console_app.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace exotune::console {

using controller::Fault;
using controller::ParamId;
using controller::ParamSet;
using ui::LogEntry;

namespace {
std::string Pct(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.0f %%", v * 100.0);
  return b;
}

// What an apply changes, for the stored event (SI units).
std::vector<EventDetail::Change> Changes(const ParamSet& from, const ParamSet& to) {
  std::vector<EventDetail::Change> out;
  for (std::size_t i = 0; i < controller::kParamCount; ++i) {
    if (from.values[i] == to.values[i]) continue;
    out.push_back({std::string(controller::kParamTable[i].name), from.values[i], to.values[i]});
  }
  return out;
}

// "gait.k_ext.left 1.20 -> 1.45 N·m/kg/rad; ..." for the log.
std::string DiffText(const ParamSet& from, const ParamSet& to) {
  std::string out;
  int n = 0;
  for (std::size_t i = 0; i < controller::kParamCount; ++i) {
    if (from.values[i] == to.values[i]) continue;
    const auto& s = controller::kParamTable[i];
    char b[160];
    std::snprintf(b, sizeof b, "%s%.*s %.*f\xE2\x86\x92%.*f", n ? "; " : "",
                  static_cast<int>(s.name.size()), s.name.data(), s.decimals,
                  from.values[i] * s.display_scale, s.decimals, to.values[i] * s.display_scale);
    out += b;
    ++n;
  }
  return n ? out : "no change";
}
}  // namespace

// [SECTION] Labels

std::string ActivityLabel(const std::string& stem) {
  static const std::pair<const char*, const char*> kNames[] = {
      {"walk_natural", "Walk, natural"},  {"walk_speedXS", "Walk, very slow"},
      {"walk_speedS", "Walk, slow"},      {"walk_speedM", "Walk, medium"},
      {"walk_speedL", "Walk, fast"},      {"stair_ascent", "Stair ascent"},
      {"stair_descent", "Stair descent"}, {"sit_to_stand", "Sit-to-stand"},
      {"stand_to_sit", "Stand-to-sit"}};
  for (const auto& [k, v] : kNames)
    if (stem.find(k) != std::string::npos) return v;
  return stem;
}

// [SECTION] Auto-ramp

void AutoRamp::Start(double target_Nm, double rate_per_s, double now_s) {
  (void)now_s;
  phase_ = ui::AssistanceView::AutoRamp::kRamping;
  target_Nm_ = target_Nm;
  rate_ = rate_per_s;
  paused_ = false;
  sent_ = false;
  status_ = "Starting the ramp...";
}

std::optional<AutoRamp::Request> AutoRamp::Update(double now_s, double loa, double peak_Nm,
                                                  double stride_age_s) {
  (void)now_s;
  if (phase_ != ui::AssistanceView::AutoRamp::kRamping) return std::nullopt;
  char b[160];
  if (peak_Nm >= target_Nm_) {
    phase_ = ui::AssistanceView::AutoRamp::kHolding;
    std::snprintf(b, sizeof b, "Reached %.1f N·m at LoA %.0f %%: holding.", peak_Nm, loa * 100);
    status_ = b;
    return Request{loa, rate_};
  }
  if (loa >= 0.999) {
    phase_ = ui::AssistanceView::AutoRamp::kHolding;
    std::snprintf(b, sizeof b, "LoA 100 %% with peak %.1f N·m (goal %.1f): holding.", peak_Nm,
                  target_Nm_);
    status_ = b;
    return std::nullopt;
  }
  if (stride_age_s > kStrideGap_s) {
    status_ = "Paused: no strides for 3 s. Walk to continue the ramp.";
    if (!paused_) {
      paused_ = true;
      return Request{loa, rate_};  // hold where we are
    }
    return std::nullopt;
  }
  std::snprintf(b, sizeof b, "Ramping at %.1f %%/s: peak %.1f of %.1f N·m.", rate_ * 100, peak_Nm,
                target_Nm_);
  status_ = b;
  if (paused_ || !sent_) {
    paused_ = false;
    sent_ = true;
    return Request{1.0, rate_};
  }
  return std::nullopt;
}

// [SECTION] Construction

ConsoleApp::ConsoleApp(DeviceSource& device, RecordStore& store,
                       const std::vector<controller::NormativeActivity>& normative,
                       PreviewOptions preview)
    : device_(device), store_(store), preview_opts_(preview) {
  static const char* kPreviewSet[] = {"walk_natural", "walk_speedS",   "walk_speedL",
                                      "stair_ascent", "stair_descent", "sit_to_stand",
                                      "stand_to_sit"};
  for (const char* key : kPreviewSet) {
    for (const auto& a : normative) {
      if (a.synthetic || a.name.find(key) == std::string::npos) continue;
      controller::EvalOptions o;
      o.loa = preview_opts_.loa;
      o.strides = preview_opts_.strides;
      o.warmup_strides = preview_opts_.warmup_strides;
      prepared_.push_back(controller::PrepareActivity(a, o));
      break;
    }
  }
  if (prepared_.empty()) model_.preview.note = "Normative data not found: no preview.";
  model_.preview.loa = preview_opts_.loa;
  model_.device.discovered = device_.Discover();
  model_.device.simulated = device_.simulated();
  model_.device.source_label = device_.Label();
  model_.participant.store_label = store_.Describe();
  model_.participant.store_error = store_.Problem();
  for (const auto& p : store_.Participants())
    model_.participant.participants.push_back({p.code, p.body_mass_kg, p.height_m});
  // One device on offer: connect to it (the clinician still sees which one).
  if (model_.device.discovered.size() == 1) {
    Handle(ui::intent::SelectDevice{model_.device.discovered[0].id});
  }
  view_.ramp_rate_edit = 0.02;
}

// [SECTION] Update

void ConsoleApp::Update(double now_s) {
  scratch_.clear();
  acks_.clear();
  DeviceStatus st;
  device_.Poll(now_s, &scratch_, &st, &acks_);
  last_poll_s_ = now_s;
  for (const auto& s : scratch_) model_.AddTelemetry(s);
  if (session_ != 0 && !scratch_.empty()) {
    try {
      store_.AddTelemetry(session_, scratch_, st.fault);
    } catch (const std::exception& e) {
      model_.participant.store_error = std::string("Telemetry not saved: ") + e.what();
    }
  }
  if (!scratch_.empty()) model_.now_s = scratch_.back().t_s;

  auto& d = model_.device;
  // Devices come and go on the network: refresh the list once a second.
  if (now_s - last_discover_s_ >= 1.0 || now_s < last_discover_s_) {
    last_discover_s_ = now_s;
    d.discovered = device_.Discover();
    d.source_label = device_.Label();
    d.simulated = device_.simulated();
  }
  d.state = model_.device.selected_id.empty() ? ui::DeviceState::kDisconnected : st.state;
  if (d.state == ui::DeviceState::kDisconnected) d.sim_truth = false;  // no device, no truth
  d.fault = st.fault;
  d.limit = st.limit;
  d.firmware_profile = st.firmware;
  d.loop_hz = st.loop_hz;
  d.overruns = st.overruns;
  d.status_age_s =
      d.state == ui::DeviceState::kDisconnected ? 0.0 : std::max(0.0, model_.now_s - st.t_s);
  d.sim_activity = device_.SimActivity();
  // A calibration this device ran to its end (the local simulation needs none).
  if (d.calibration == ui::DeviceView::Calibration::kRunning && st.calibration != d.calibration &&
      d.state != ui::DeviceState::kDisconnected) {
    using C = ui::DeviceView::Calibration;
    if (st.calibration == C::kDone)
      Event("device", "IMUs calibrated: " + st.calibration_text, LogEntry::Level::kInfo);
    else if (st.calibration == C::kRefused)
      Event("device", "IMU calibration refused: " + st.calibration_text, LogEntry::Level::kWarning);
  }
  d.calibration = st.calibration;
  d.calibration_text = st.calibration_text;
  if (st.controlled_by != d.controlled_by) {
    if (!st.controlled_by.empty())
      Event("device",
            "controlled by another console (" + st.controlled_by +
                "): only Stop and the e-stop are taken from here until it is gone",
            LogEntry::Level::kWarning);
    else if (d.state != ui::DeviceState::kDisconnected)
      Event("device", "no other console controls the device now", LogEntry::Level::kInfo);
    d.controlled_by = st.controlled_by;
  }
  d.sim_activities = device_.SimActivities();

  if (st.fault != last_fault_) {
    if (st.fault != Fault::kNone) {
      auto_ramp_.Cancel();
      EventDetail d;
      // A stop this console pressed is already recorded (as an e-stop from the console):
      // the device latching it is that stop's confirmation, recorded as the fault it
      // latched. A stop nobody here pressed (the device's button, another console) is an
      // e-stop from the device.
      const bool ours = st.fault == Fault::kEstop && model_.now_s - estop_pressed_s_ < 5.0;
      if (st.fault == Fault::kEstop && !ours) {
        d.estop = EventDetail::EstopSource::kDevice;
      } else {
        d.fault = EventDetail::Fault{static_cast<std::uint16_t>(st.fault), false};
      }
      Event(st.fault == Fault::kEstop && !ours ? "estop" : "fault",
            st.fault == Fault::kEstop
                ? std::string(ours ? "Stop confirmed by the device: torque ramped to zero"
                                   : "Stopped at the device: torque ramped to zero")
                : "Fault: " + std::string(controller::ToString(st.fault)),
            LogEntry::Level::kFault, std::move(d));
    } else {
      EventDetail d;
      d.fault = EventDetail::Fault{static_cast<std::uint16_t>(last_fault_), true};
      Event("fault", "Fault cleared: assistance restarts from LoA 0 %", LogEntry::Level::kInfo,
            std::move(d));
    }
    last_fault_ = st.fault;
  }

  auto& a = model_.assistance;
  a.running = st.running;
  a.loa = st.loa;
  a.loa_target = st.loa_target;
  a.rate_max_per_s = st.loa_rate_max_per_s;
  a.rate_per_s = view_.ramp_rate_edit;

  auto& p = model_.params;
  if (p.draft == p.applied) p.draft = st.applied;  // an untouched draft follows the device
  p.applied = st.applied;
  p.applied_version = st.applied_version;
  p.assisting = st.running || st.loa > 0.0;
  model_.preview.body_mass_kg = st.body_mass_kg;

  for (const auto& ack : acks_) OnAck(ack);
  if (apply_ && model_.now_s - apply_->sent_s > kApplyTimeout_s) {
    p.apply = {ui::ApplyStatus::State::kLost, apply_->id, 0,
               "The device did not answer: nothing was applied, the draft is kept."};
    EventDetail d;
    d.ack = EventDetail::Ack{apply_->id, EventDetail::AckResult::kTimeout, "no answer",
                             model_.now_s - apply_->sent_s};
    Event("ack", "Apply got no answer from the device; draft kept", LogEntry::Level::kWarning,
          std::move(d));
    apply_.reset();
  }

  // Strides for the auto-ramp (it waits while nobody walks).
  for (int s = 0; s < 2; ++s) {
    if (model_.strides.side(s).strides != last_strides_[s] ||
        (model_.strides.side(s).strides == static_cast<int>(model_.strides.keep()) &&
         !scratch_.empty() && scratch_.back().heel_strike[static_cast<std::size_t>(s)])) {
      last_strides_[s] = model_.strides.side(s).strides;
      last_stride_s_ = model_.now_s;
    }
  }
  for (const auto& smp : scratch_)
    if (smp.heel_strike[0] || smp.heel_strike[1]) last_stride_s_ = smp.t_s;
  if (auto req = auto_ramp_.Update(model_.now_s, st.loa, RecentPeakExtension_Nm(),
                                   model_.now_s - last_stride_s_)) {
    DeviceCommand c;
    c.kind = DeviceCommand::Kind::kSetLoa;
    c.loa_target = req->target;
    c.rate_per_s = req->rate_per_s;
    Send(c);
    if (auto_ramp_.phase() == ui::AssistanceView::AutoRamp::kHolding) {
      EventDetail d;
      d.loa = EventDetail::Loa{req->target, req->rate_per_s};
      Event("loa", "Auto-ramp: " + auto_ramp_.status(), LogEntry::Level::kChange, std::move(d));
    }
  }
  a.auto_ramp = auto_ramp_.phase();
  a.auto_status = auto_ramp_.status();
  a.auto_target_Nm = auto_ramp_.target_Nm();

  const bool applied_changed = !preview_valid_ || p.applied != preview_applied_;
  if (applied_changed || p.draft != preview_draft_) RefreshPreview(applied_changed);
}

double ConsoleApp::RecentPeakExtension_Nm() const {
  const auto& t = model_.traces;
  double peak = 0.0;
  for (std::size_t i = t.LowerBound(model_.now_s - 2.0); i < t.size(); ++i) {
    peak = std::max(peak, -static_cast<double>(t.value(ui::Channel::kTauCmdLeft, i)));
    peak = std::max(peak, -static_cast<double>(t.value(ui::Channel::kTauCmdRight, i)));
  }
  return peak;
}

// [SECTION] Intents

void ConsoleApp::Execute(const ui::UiIntents& intents) {
  for (const auto& i : intents.items) Handle(i);
}

void ConsoleApp::Event(std::string kind, std::string text, LogEntry::Level level,
                       EventDetail detail) {
  model_.Log(level, text);
  Record(std::move(kind), std::move(text), std::move(detail));
}

void ConsoleApp::Record(std::string kind, std::string text, EventDetail detail) {
  if (session_ == 0) return;
  try {
    store_.AddEvent(session_, {model_.now_s, std::move(kind), std::move(text), std::move(detail)});
  } catch (const std::exception& e) {
    model_.participant.store_error = std::string("Not saved (kept in memory): ") + e.what();
  }
}

void ConsoleApp::RefreshSessions() {
  auto& rv = model_.review;
  rv.sessions.clear();
  const auto& part = model_.participant;
  if (part.active < 0) return;
  try {
    for (const auto& s :
         store_.Sessions(part.participants[static_cast<std::size_t>(part.active)].code))
      rv.sessions.push_back({s.id, s.label});
  } catch (const std::exception& e) {
    model_.participant.store_error = std::string("Cannot list sessions: ") + e.what();
  }
}

void ConsoleApp::Review(int session) {
  auto& rv = model_.review;
  rv.selected = session;
  rv.events.clear();
  if (session == 0) return;
  try {
    double start_s = 0.0;
    const auto& part = model_.participant;
    if (part.active >= 0)
      for (const auto& s :
           store_.Sessions(part.participants[static_cast<std::size_t>(part.active)].code))
        if (s.id == session) start_s = s.start_s;
    for (const auto& e : store_.Events(session)) {
      LogEntry::Level level = LogEntry::Level::kInfo;
      if (e.kind == "estop" || e.kind == "fault") level = LogEntry::Level::kFault;
      if (e.kind == "loa" || e.kind == "apply" || e.kind == "revert" || e.kind == "ack")
        level = LogEntry::Level::kChange;
      rv.events.push_back({std::max(0.0, e.t_s - start_s), level, "[" + e.kind + "] " + e.text});
    }
    if (rv.events.empty()) rv.events.push_back({0.0, LogEntry::Level::kInfo, "(no events)"});
  } catch (const std::exception& e) {
    rv.events.push_back(
        {0.0, LogEntry::Level::kWarning, std::string("Cannot read the session: ") + e.what()});
  }
}

void ConsoleApp::Export(int which) {
  const int session = which != 0 ? which : session_ != 0 ? session_ : last_session_;
  if (session == 0) {
    model_.Log(LogEntry::Level::kWarning, "No session to export: start one first.");
    return;
  }
  try {
    const ExportResult r = store_.ExportSession(session);
    Event("export",
          "Session exported to " + r.dir + " (" + std::to_string(r.events) + " events, " +
              std::to_string(r.samples) + " samples)",
          LogEntry::Level::kInfo);
  } catch (const std::exception& e) {
    model_.Log(LogEntry::Level::kWarning, std::string("Export failed: ") + e.what());
  }
}

std::uint64_t ConsoleApp::Send(DeviceCommand cmd) {
  cmd.request_id = next_request_++;
  device_.Send(cmd);
  return cmd.request_id;
}

void ConsoleApp::SendParams(const ParamSet& params, std::string note, std::string kind) {
  auto& p = model_.params;
  if (apply_) {
    model_.Log(LogEntry::Level::kWarning, "An apply is already on its way; wait for its answer.");
    return;
  }
  const auto v = controller::ValidateSet(params);
  if (!v.ok()) {
    p.apply = {ui::ApplyStatus::State::kRejected, 0, 0,
               std::string(controller::Spec(v.id).name) + " " +
                   std::string(controller::ToString(v.error))};
    return;
  }
  DeviceCommand c;
  c.kind = DeviceCommand::Kind::kSetParams;
  c.params = params;
  const auto& versions = model_.participant.versions;
  c.version = versions.empty() ? 1 : versions.back().version + 1;
  InFlight f;
  f.params = params;
  f.version = c.version;
  f.parent = p.applied_version;
  f.note = std::move(note);
  f.kind = kind;
  f.sent_s = model_.now_s;
  f.id = Send(c);
  p.apply = {ui::ApplyStatus::State::kPending, f.id, c.version, {}};
  // The participant's words are their own event (typed feedback in the database); the
  // session log shows them with the apply.
  if (!f.note.empty() && kind == "apply") {
    EventDetail fb;
    fb.profile_version = c.version;
    Record("feedback", f.note, std::move(fb));
  }
  EventDetail d;
  d.apply = EventDetail::Apply{f.id, c.version, Changes(p.applied, params)};
  Event(kind,
        "Apply requested (" + DiffText(p.applied, params) + ")" +
            (f.note.empty() ? std::string() : "; feedback: \"" + f.note + "\""),
        LogEntry::Level::kChange, std::move(d));
  apply_ = std::move(f);
}

void ConsoleApp::Handle(const ui::Intent& intent) {
  namespace in = ui::intent;
  auto& m = model_;
  std::visit(
      [&](const auto& x) {
        using T = std::decay_t<decltype(x)>;
        if constexpr (std::is_same_v<T, in::EStop>) {
          DeviceCommand c;
          c.kind = DeviceCommand::Kind::kEstop;
          Send(c);
          auto_ramp_.Cancel();
          EventDetail d;
          d.estop = EventDetail::EstopSource::kConsole;
          estop_pressed_s_ = m.now_s;
          Event("estop", "STOP pressed", LogEntry::Level::kFault, std::move(d));
        } else if constexpr (std::is_same_v<T, in::ClearFault>) {
          DeviceCommand c;
          c.kind = DeviceCommand::Kind::kClearFault;
          Send(c);
          Event("fault", "Clear requested", LogEntry::Level::kInfo);
        } else if constexpr (std::is_same_v<T, in::SelectDevice>) {
          if (device_.Select(x.id)) {
            m.device.selected_id = x.id;
            m.device.source_label = device_.Label();
            m.device.simulated = device_.simulated();
            Event("device", "Connected to " + x.id + " (" + device_.Label() + ")",
                  LogEntry::Level::kInfo);
          } else {
            Event("device", "Could not connect to " + x.id, LogEntry::Level::kWarning);
          }
        } else if constexpr (std::is_same_v<T, in::SetSimActivity>) {
          device_.SetSimActivity(x.name);
          Event("sim", "Simulated activity: " + x.name, LogEntry::Level::kInfo);
        } else if constexpr (std::is_same_v<T, in::CalibrateImus>) {
          DeviceCommand c;
          c.kind = DeviceCommand::Kind::kCalibrate;
          Send(c);
          Event("device", "IMU calibration requested: the participant stands still",
                LogEntry::Level::kInfo);
        } else if constexpr (std::is_same_v<T, in::InjectSimFault>) {
          device_.InjectFault(x.fault);
        } else if constexpr (std::is_same_v<T, in::StartAssistance>) {
          DeviceCommand c;
          c.kind = DeviceCommand::Kind::kStart;
          Send(c);
          Event("loa", "Assistance started at LoA 0 %", LogEntry::Level::kChange);
        } else if constexpr (std::is_same_v<T, in::StopAssistance>) {
          DeviceCommand c;
          c.kind = DeviceCommand::Kind::kStop;
          Send(c);
          auto_ramp_.Cancel();
          Event("loa", "Assistance stopping: LoA ramps to 0 %", LogEntry::Level::kChange);
        } else if constexpr (std::is_same_v<T, in::SetLoaTarget>) {
          DeviceCommand c;
          c.kind = DeviceCommand::Kind::kSetLoa;
          c.loa_target = x.target;
          c.rate_per_s = x.rate_per_s;
          Send(c);
          auto_ramp_.Cancel();
          char b[96];
          std::snprintf(b, sizeof b, "LoA target %s at %.1f %%/s", Pct(x.target).c_str(),
                        x.rate_per_s * 100.0);
          EventDetail d;
          d.loa = EventDetail::Loa{x.target, x.rate_per_s};
          Event("loa", b, LogEntry::Level::kChange, std::move(d));
        } else if constexpr (std::is_same_v<T, in::StartAutoRamp>) {
          if (!m.assistance.running) Handle(in::StartAssistance{});
          auto_ramp_.Start(x.target_Nm, x.rate_per_s, m.now_s);
          last_stride_s_ = m.now_s;  // give the participant a moment to walk
          char b[96];
          std::snprintf(b, sizeof b, "Auto-ramp to %.1f N·m at %.1f %%/s", x.target_Nm,
                        x.rate_per_s * 100.0);
          Event("loa", b, LogEntry::Level::kChange);
        } else if constexpr (std::is_same_v<T, in::CancelAutoRamp>) {
          auto_ramp_.Cancel();
          DeviceCommand c;
          c.kind = DeviceCommand::Kind::kSetLoa;
          c.loa_target = m.assistance.loa;
          c.rate_per_s = view_.ramp_rate_edit;
          Send(c);
          Event("loa", "Auto-ramp cancelled; holding LoA " + Pct(m.assistance.loa),
                LogEntry::Level::kChange);
        } else if constexpr (std::is_same_v<T, in::SetDraftParam>) {
          if (controller::ValidateParam(x.id, x.value) == controller::ParamError::kOk)
            m.params.draft[x.id] = x.value;
        } else if constexpr (std::is_same_v<T, in::DiscardDraft>) {
          m.params.draft = m.params.applied;
          Event("draft", "Draft discarded", LogEntry::Level::kInfo);
        } else if constexpr (std::is_same_v<T, in::ApplyDraft>) {
          SendParams(m.params.draft, x.note, "apply");
        } else if constexpr (std::is_same_v<T, in::RevertToVersion>) {
          for (const auto& v : m.participant.versions) {
            if (v.version != x.version) continue;
            m.params.draft = v.params;
            SendParams(v.params, "revert to v" + std::to_string(v.version), "revert");
          }
        } else if constexpr (std::is_same_v<T, in::SelectParticipant>) {
          LoadParticipant(x.code);
        } else if constexpr (std::is_same_v<T, in::CreateParticipant>) {
          try {
            store_.CreateParticipant({x.code, x.body_mass_kg, x.height_m});
            m.participant.participants.push_back({x.code, x.body_mass_kg, x.height_m});
            Event("participant", "Participant " + x.code + " created", LogEntry::Level::kInfo);
            LoadParticipant(x.code);
          } catch (const std::exception& e) {
            m.Log(LogEntry::Level::kWarning, e.what());
          }
        } else if constexpr (std::is_same_v<T, in::StartSession>) {
          if (m.participant.active < 0 || m.participant.session_active) return;
          const auto& code =
              m.participant.participants[static_cast<std::size_t>(m.participant.active)].code;
          try {
            SessionStart start;
            start.kind = x.kind == in::StartSession::Kind::kRefinement ? SessionKind::kRefinement
                                                                       : SessionKind::kAcclimation;
            start.device_id = m.device.selected_id;
            session_ = store_.StartSession(code, m.now_s, start);
          } catch (const std::exception& e) {
            m.participant.store_error = std::string("Not saved (kept in memory): ") + e.what();
          }
          m.participant.session_active = true;
          RefreshSessions();
          m.participant.session_start_s = m.now_s;
          Event("session", "Session started with " + code, LogEntry::Level::kInfo);
        } else if constexpr (std::is_same_v<T, in::EndSession>) {
          if (!m.participant.session_active) return;
          Event("session", "Session ended", LogEntry::Level::kInfo);
          try {
            store_.EndSession(session_, m.now_s);
          } catch (const std::exception& e) {
            m.participant.store_error = std::string("Not saved: ") + e.what();
          }
          last_session_ = session_;
          session_ = 0;
          m.participant.session_active = false;
          RefreshSessions();
        } else if constexpr (std::is_same_v<T, in::AddNote>) {
          Event("note", "Note: " + x.text, LogEntry::Level::kInfo);
        } else if constexpr (std::is_same_v<T, in::ExportSession>) {
          Export(x.session);
        } else if constexpr (std::is_same_v<T, in::ReviewSession>) {
          Review(x.session);
        } else if constexpr (std::is_same_v<T, in::SetFontScale>) {
          font_scale_request_ = std::clamp(x.scale, 0.75f, 2.5f);
        }
      },
      intent);
}

void ConsoleApp::LoadParticipant(const std::string& code) {
  auto& part = model_.participant;
  for (std::size_t i = 0; i < part.participants.size(); ++i) {
    if (part.participants[i].code != code) continue;
    part.active = static_cast<int>(i);
    RefreshSessions();
    Review(0);
    part.versions.clear();
    std::vector<VersionRecord> stored;
    try {
      stored = store_.Versions(code);
      for (const auto& v : stored)
        part.versions.push_back({v.version, v.parent, v.t_s, v.author, v.note, v.params});
    } catch (const std::exception& e) {
      part.store_error = std::string("Cannot read versions: ") + e.what();
    }
    DeviceCommand c;
    c.kind = DeviceCommand::Kind::kSetBodyMass;
    c.body_mass_kg = part.participants[i].body_mass_kg;
    c.participant_code = code;
    Send(c);
    Event("participant", "Participant " + code + " selected", LogEntry::Level::kInfo);
    // The active profile loads (the storage's active version; else the newest): into
    // the draft, applied when the clinician applies it.
    int active = -1;
    for (const auto& v : stored)
      if (v.active) active = v.version;
    const ui::ProfileVersion* load = part.versions.empty() ? nullptr : &part.versions.back();
    for (const auto& v : part.versions)
      if (v.version == active) load = &v;
    if (load && load->params != model_.params.applied) {
      model_.params.draft = load->params;
      Event("profile", "Profile v" + std::to_string(load->version) + " loaded into the draft",
            LogEntry::Level::kInfo);
    }
    return;
  }
}

// [SECTION] Acks

void ConsoleApp::OnAck(const CommandAck& ack) {
  auto& p = model_.params;
  if (ack.kind == DeviceCommand::Kind::kSetParams && apply_ && ack.request_id == apply_->id) {
    if (ack.accepted) {
      int version = apply_->version;
      const auto& part = model_.participant;
      if (part.active >= 0) {
        try {
          VersionRecord r;
          r.parent = apply_->parent;
          r.t_s = model_.now_s;
          r.author = "clinician";
          r.note = apply_->note;
          r.params = apply_->params;
          version =
              store_.SaveVersion(part.participants[static_cast<std::size_t>(part.active)].code, r);
        } catch (const std::exception& e) {
          model_.participant.store_error =
              std::string("Version not saved (kept in memory): ") + e.what();
        }
      }
      model_.participant.versions.push_back(
          {version, apply_->parent, model_.now_s, "clinician", apply_->note, apply_->params});
      p.apply = {ui::ApplyStatus::State::kAccepted, ack.request_id, version,
                 "Applied as v" + std::to_string(version) + " at " +
                     std::to_string(static_cast<int>(model_.now_s)) + " s"};
      model_.AddMarker(model_.now_s, ui::TraceMarker::Kind::kParamChange,
                       "v" + std::to_string(version));
      EventDetail d;
      d.ack = EventDetail::Ack{
          ack.request_id, EventDetail::AckResult::kAccepted, {}, model_.now_s - apply_->sent_s};
      Event("ack", "Device applied v" + std::to_string(version), LogEntry::Level::kChange,
            std::move(d));
    } else {
      p.apply = {ui::ApplyStatus::State::kRejected, ack.request_id, 0, ack.reason};
      EventDetail d;
      d.ack = EventDetail::Ack{ack.request_id, EventDetail::AckResult::kRejected, ack.reason,
                               model_.now_s - apply_->sent_s};
      Event("ack", "Device refused the apply: " + ack.reason, LogEntry::Level::kWarning,
            std::move(d));
    }
    apply_.reset();
    return;
  }
  if (!ack.accepted) {
    Event("ack", "Device refused: " + ack.reason, LogEntry::Level::kWarning);
  } else if (!ack.reason.empty()) {
    Event("ack", ack.reason, LogEntry::Level::kInfo);
  }
}

// [SECTION] Preview

void ConsoleApp::RefreshPreview(bool applied_changed) {
  auto& pv = model_.preview;
  const auto& p = model_.params;
  controller::EvalOptions o;
  o.loa = preview_opts_.loa;
  o.strides = preview_opts_.strides;
  o.warmup_strides = preview_opts_.warmup_strides;
  o.body_mass_kg = model_.preview.body_mass_kg;
  if (pv.activities.size() != prepared_.size()) pv.activities.assign(prepared_.size(), {});
  const bool draft_differs = p.draft != p.applied;
  auto to_f = [](const std::vector<double>& v) { return std::vector<float>(v.begin(), v.end()); };
  for (std::size_t i = 0; i < prepared_.size(); ++i) {
    auto& a = pv.activities[i];
    if (applied_changed) {
      const auto r = controller::EvaluatePrepared(p.applied, prepared_[i], o);
      a.name = r.name;
      a.label = ActivityLabel(r.name);
      a.sim_power_applied = r.sim_power;
      a.sim_torque_applied = r.sim_torque;
      a.peak_ext_applied_Nm = r.peak_extension_Nm;
      a.phase = to_f(r.phase);
      a.bio_torque = to_f(r.bio_moment_Nm_per_kg);
      a.bio_power = to_f(r.bio_power_W_per_kg);
      a.exo_torque_applied = to_f(r.exo_torque_Nm_per_kg);
      a.exo_power_applied = to_f(r.exo_power_W_per_kg);
    }
    if (draft_differs) {
      const auto r = controller::EvaluatePrepared(p.draft, prepared_[i], o);
      a.sim_power_draft = r.sim_power;
      a.sim_torque_draft = r.sim_torque;
      a.peak_ext_draft_Nm = r.peak_extension_Nm;
      a.exo_torque_draft = to_f(r.exo_torque_Nm_per_kg);
      a.exo_power_draft = to_f(r.exo_power_W_per_kg);
    } else {
      a.sim_power_draft = a.sim_power_applied;
      a.sim_torque_draft = a.sim_torque_applied;
      a.peak_ext_draft_Nm = a.peak_ext_applied_Nm;
      a.exo_torque_draft = a.exo_torque_applied;
      a.exo_power_draft = a.exo_power_applied;
    }
  }
  pv.draft_differs = draft_differs;
  preview_draft_ = p.draft;
  preview_applied_ = p.applied;
  preview_valid_ = true;
}

// [SECTION] Queries

std::optional<double> ConsoleApp::Query(std::string_view n) const {
  const auto& m = model_;
  const auto& L = m.strides.side(0);
  const auto& R = m.strides.side(1);
  if (n == "t_s") return m.now_s;
  if (n == "loa_pct") return m.assistance.loa * 100.0;
  if (n == "loa_target_pct") return m.assistance.loa_target * 100.0;
  if (n == "running") return m.assistance.running ? 1.0 : 0.0;
  if (n == "auto_ramp") return static_cast<double>(m.assistance.auto_ramp);
  if (n == "peak_ext_left_Nm") return L.peak_extension_Nm;
  if (n == "peak_ext_right_Nm") return R.peak_extension_Nm;
  if (n == "peak_ext_Nm") return std::max(L.peak_extension_Nm, R.peak_extension_Nm);
  if (n == "recent_peak_ext_Nm") return RecentPeakExtension_Nm();
  if (n == "strides_left") return L.strides;
  if (n == "strides_right") return R.strides;
  if (n == "state") return static_cast<double>(m.device.state);
  if (n == "fault") return static_cast<double>(m.device.fault);
  if (n == "calibration") return static_cast<double>(m.device.calibration);
  if (n == "controlled_elsewhere") return m.device.controlled_by.empty() ? 0.0 : 1.0;
  if (n == "draft_changes") return m.params.DraftChanges();
  if (n == "applied_version") return m.params.applied_version;
  if (n == "apply_state") return static_cast<double>(m.params.apply.state);
  if (n == "versions") return static_cast<double>(m.participant.versions.size());
  if (n == "participants") return static_cast<double>(m.participant.participants.size());
  if (n == "session_active") return m.participant.session_active ? 1.0 : 0.0;
  if (n == "log_entries") return static_cast<double>(m.log.size());
  if (n == "preview_activities") return static_cast<double>(m.preview.activities.size());
  if (n.rfind("draft.", 0) == 0 || n.rfind("applied.", 0) == 0) {
    const bool draft = n[0] == 'd';
    const auto id = controller::FindParam(n.substr(draft ? 6 : 8));
    if (!id) return std::nullopt;
    return draft ? m.params.draft[*id] : m.params.applied[*id];
  }
  return std::nullopt;
}

}  // namespace exotune::console
