#include "exotune/link/validation.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>

namespace exotune::link {

using controller::FindParam;
using controller::kParamCount;
using controller::kParamTable;
using controller::ParamError;
using controller::ParamId;
using controller::ParamSet;

namespace {

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

Verdict Reject(Reason r, std::string text) {
  Verdict v;
  v.result = AckResult::kRejected;
  v.reason = r;
  v.text = std::move(text);
  return v;
}

bool Finite(double v) { return std::isfinite(v); }

bool ValidCode(std::string_view s) {
  if (s.empty() || s.size() > kParticipantCodeMax) return false;
  return std::all_of(s.begin(), s.end(), [](char c) {
    return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '.' ||
           c == '_' || c == '-';
  });
}

}  // namespace

Reason ParseParamSet(const std::vector<NamedValue>& values, ParamSet* out, std::string* text) {
  if (values.size() > kMaxParamsOnWire) {
    *text = "too many values (" + std::to_string(values.size()) + ")";
    return Reason::kTooManyParams;
  }
  std::array<bool, kParamCount> seen{};
  ParamSet p = ParamSet::Defaults();
  for (const auto& nv : values) {
    const auto id = FindParam(nv.name);
    if (!id) {
      *text = "unknown parameter '" + nv.name + "'";
      return Reason::kUnknownParam;
    }
    const auto i = static_cast<std::size_t>(*id);
    if (seen[i]) {
      *text = "parameter '" + nv.name + "' given twice";
      return Reason::kDuplicateParam;
    }
    seen[i] = true;
    const auto& spec = kParamTable[i];
    switch (controller::ValidateParam(*id, nv.value)) {
      case ParamError::kOk:
        break;
      case ParamError::kNonFinite:
        *text = std::string(spec.name) + " is not a finite number";
        return Reason::kNonFinite;
      case ParamError::kBelowMin:
        *text = std::string(spec.name) + " = " + Num(nv.value) + " below minimum " + Num(spec.min) +
                " " + std::string(spec.unit);
        return Reason::kOutOfRange;
      case ParamError::kAboveMax:
      case ParamError::kInconsistent:
        *text = std::string(spec.name) + " = " + Num(nv.value) + " above maximum " + Num(spec.max) +
                " " + std::string(spec.unit);
        return Reason::kOutOfRange;
    }
    p.values[i] = nv.value;
  }
  for (std::size_t i = 0; i < kParamCount; ++i) {
    if (!seen[i]) {
      *text = "parameter '" + std::string(kParamTable[i].name) + "' missing: a set is sent whole";
      return Reason::kMissingParam;
    }
  }
  const auto whole = controller::ValidateSet(p);
  if (!whole.ok()) {
    *text = std::string(controller::Spec(whole.id).name) + ": " +
            std::string(controller::ToString(whole.error));
    return Reason::kInconsistentParams;
  }
  *out = p;
  return Reason::kOk;
}

Verdict ValidateCommand(const Command& c, const DeviceView& view) {
  if (c.console_id.empty() || c.console_id.size() > kConsoleIdMax)
    return Reject(Reason::kBadConsoleId, "console id missing or too long");
  Verdict v;
  v.result = AckResult::kAccepted;
  v.command.kind = c.kind;
  v.command.request_id = c.request_id;
  const bool assisting = view.state == DeviceState::kAssisting;
  const bool faulted = view.fault != controller::Fault::kNone && controller::IsLatching(view.fault);

  switch (c.kind) {
    case CommandKind::kSetParams: {
      if (c.values.size() > kMaxParamsOnWire)
        return Reject(Reason::kTooManyParams, "too many values");
      if (c.schema_hash != controller::kSchemaHash) {
        char buf[96];
        std::snprintf(buf, sizeof buf, "schema hash %016llx, device table is %016llx",
                      static_cast<unsigned long long>(c.schema_hash),
                      static_cast<unsigned long long>(controller::kSchemaHash));
        return Reject(Reason::kSchemaMismatch, buf);
      }
      std::string text;
      ParamSet p;
      if (const Reason r = ParseParamSet(c.values, &p, &text); r != Reason::kOk)
        return Reject(r, text);
      if (c.based_on_version != view.params_version)
        return Reject(Reason::kStaleVersion,
                      "based on version " + std::to_string(c.based_on_version) +
                          ", device is at version " + std::to_string(view.params_version));
      if (assisting) {
        for (std::size_t i = 0; i < kParamCount; ++i) {
          if (!kParamTable[i].live && p.values[i] != view.params.values[i])
            return Reject(Reason::kRefusedWhileAssisting,
                          std::string(kParamTable[i].name) +
                              " may change only when stopped; nothing applied");
        }
        v.text = "applied with a " + Num(kCrossfadeTime_s) + " s cross-fade";
      } else {
        v.text = "applied";
      }
      v.command.params = p;
      v.command.params_version = view.params_version + 1;
      return v;
    }
    case CommandKind::kSetParticipant: {
      if (!ValidCode(c.participant_code))
        return Reject(Reason::kBadParticipantCode,
                      "participant code must be 1-32 characters of A-Z a-z 0-9 . _ -");
      if (!Finite(c.body_mass_kg)) return Reject(Reason::kNonFinite, "body mass not finite");
      if (!(c.body_mass_kg > kBodyMassMin_kg && c.body_mass_kg < kBodyMassMax_kg))
        return Reject(Reason::kBadBodyMass,
                      "body mass " + Num(c.body_mass_kg) + " kg outside (20, 250) kg");
      if (assisting)
        return Reject(Reason::kRefusedWhileAssisting,
                      "the participant (body mass scales the law) changes only when stopped");
      v.command.participant_code.Set(c.participant_code);
      v.command.body_mass_kg = c.body_mass_kg;
      v.text = "participant set";
      return v;
    }
    case CommandKind::kSetLoa: {
      if (!Finite(c.loa_target) || !Finite(c.loa_rate_per_s))
        return Reject(Reason::kNonFinite, "LoA target and rate must be finite");
      if (c.loa_target < 0.0 || c.loa_target > 1.0)
        return Reject(Reason::kAbsurdLoaTarget,
                      "LoA target " + Num(c.loa_target) + " outside [0, 1]; nothing changed");
      if (!(c.loa_rate_per_s > 0.0))
        return Reject(Reason::kBadLoaRate,
                      "LoA ramp rate " + Num(c.loa_rate_per_s) + " /s must be > 0");
      if (faulted)
        return Reject(Reason::kFaultLatched, std::string("fault latched (") +
                                                 std::string(ToString(view.fault)) +
                                                 "): clear it first");
      double target = c.loa_target;
      double rate = c.loa_rate_per_s;
      const double loa_max = std::clamp(view.loa_max, 0.0, 1.0);
      const double rate_max = view.params[ParamId::kOutLoaRateMax];
      std::string text = "LoA target " + Num(target) + " at " + Num(rate) + " /s";
      if (target > loa_max) {
        target = loa_max;
        v.result = AckResult::kAcceptedClamped;
        v.reason = Reason::kLoaTargetClamped;
        text = "LoA target clamped to the device limit " + Num(loa_max);
      }
      if (rate > rate_max) {
        rate = rate_max;
        v.result = AckResult::kAcceptedClamped;
        if (v.reason == Reason::kOk) {
          v.reason = Reason::kLoaRateClamped;
          text = "ramp rate clamped to output.loa_rate_max " + Num(rate_max) + " /s";
        } else {
          text += "; ramp rate clamped to " + Num(rate_max) + " /s";
        }
      }
      v.command.loa_target = target;
      v.command.loa_rate_per_s = rate;
      v.text = text;
      return v;
    }
    case CommandKind::kStart:
      if (faulted)
        return Reject(Reason::kFaultLatched, std::string("fault latched (") +
                                                 std::string(ToString(view.fault)) +
                                                 "): clear it first");
      if (view.state == DeviceState::kInit)
        return Reject(Reason::kNotReady, "device not ready (starting up)");
      v.text = assisting ? "already assisting" : "starting";
      return v;
    case CommandKind::kStop:
      v.text = "stopping";
      return v;
    case CommandKind::kEstop:
      v.text = "e-stop: zero torque from the next tick";
      return v;
    case CommandKind::kClearFault:
      v.text = faulted ? "fault cleared; assistance restarts from LoA 0" : "no fault latched";
      return v;
    case CommandKind::kCalibrate:
      if (assisting)
        return Reject(Reason::kRefusedWhileAssisting,
                      "calibration needs the participant standing still, assistance off");
      if (view.state == DeviceState::kInit)
        return Reject(Reason::kNotReady, "device not ready (starting up)");
      v.text = "calibrating: the participant stands still";
      return v;
  }
  return Reject(Reason::kUnknownKind,
                "unknown command kind " + std::to_string(static_cast<int>(c.kind)));
}

void ParamCrossfade::Start(const ParamSet& from, const ParamSet& to, double duration_s) noexcept {
  from_ = active_ ? now_ : from;  // a new change mid-fade starts from where we are
  to_ = to;
  now_ = from_;
  t_s_ = 0.0;
  duration_s_ = duration_s > 0.0 ? duration_s : kCrossfadeTime_s;
  active_ = true;
}

const ParamSet& ParamCrossfade::Step(double dt_s) noexcept {
  if (!active_) return to_;
  t_s_ += dt_s;
  const double w = std::clamp(t_s_ / duration_s_, 0.0, 1.0);
  for (std::size_t i = 0; i < kParamCount; ++i) {
    const auto& s = kParamTable[i];
    if (!s.live || w >= 1.0) {
      now_.values[i] = to_.values[i];
    } else {
      now_.values[i] = std::clamp((1.0 - w) * from_.values[i] + w * to_.values[i], s.min, s.max);
    }
  }
  if (w >= 1.0) active_ = false;
  return now_;
}

LoopVerdict ApplyToController(const LoopCommand& cmd, DeviceState state, controller::Controller* c,
                              ParamCrossfade* fade) noexcept {
  LoopVerdict v;
  switch (cmd.kind) {
    case CommandKind::kSetParams: {
      if (state == DeviceState::kAssisting && fade != nullptr) {
        for (std::size_t i = 0; i < kParamCount; ++i) {
          if (!kParamTable[i].live && cmd.params.values[i] != c->params().values[i]) {
            v.accepted = false;
            v.reason = Reason::kRefusedWhileAssisting;
            v.text = "a parameter that changes only when stopped differs (started meanwhile)";
            return v;
          }
        }
        fade->Start(c->params(), cmd.params);
        // The first blended set is applied now; the loop steps the rest every tick.
        if (!c->SetParams(fade->Step(0.0)).ok()) {
          v.accepted = false;
          v.reason = Reason::kLoopRefused;
          v.text = "the law refused the set";
        }
        return v;
      }
      if (fade != nullptr) fade->Cancel();
      if (!c->SetParams(cmd.params).ok()) {
        v.accepted = false;
        v.reason = Reason::kLoopRefused;
        v.text = "the law refused the set";
      }
      return v;
    }
    case CommandKind::kSetParticipant:
      if (state == DeviceState::kAssisting) {
        v.accepted = false;
        v.reason = Reason::kRefusedWhileAssisting;
        v.text = "assisting (started meanwhile): participant not changed";
        return v;
      }
      if (!c->SetBodyMass(cmd.body_mass_kg)) {
        v.accepted = false;
        v.reason = Reason::kBadBodyMass;
        v.text = "the law refused the body mass";
      }
      return v;
    case CommandKind::kSetLoa: {
      const auto r = c->RequestLoa(cmd.loa_target, cmd.loa_rate_per_s);
      if (r.refused) {
        v.accepted = false;
        v.reason = Reason::kFaultLatched;
        v.text = "the law refused the request (fault latched)";
        return v;
      }
      v.loa_target = r.target;
      v.loa_rate_per_s = r.rate_per_s;
      v.clamped = r.target_clamped || r.rate_clamped;
      return v;
    }
    case CommandKind::kClearFault:
      c->ClearFault();
      return v;
    case CommandKind::kStart:
    case CommandKind::kStop:
    case CommandKind::kEstop:
    case CommandKind::kCalibrate:  // a bare Controller has no IMUs: nothing to do
      return v;
  }
  v.accepted = false;
  v.reason = Reason::kUnknownKind;
  v.text = "unknown command kind";
  return v;
}

}  // namespace exotune::link
