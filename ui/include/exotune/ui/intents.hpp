// What the views ask for (STYLE.md R12). Views never act: they append intents, and the
// composition root (app/console) executes them after the frame, through the device
// link and the records store. An intent is a plain value, so a test can draw a view,
// press a widget and check exactly what was asked.
#pragma once

#include <cstdint>
#include <exotune/controller/fault.hpp>
#include <exotune/controller/params.hpp>
#include <string>
#include <variant>
#include <vector>

namespace exotune::ui {

namespace intent {
// Device.
struct EStop {};       // the stop: torque ramps to zero at once, latched until cleared
struct ClearFault {};  // clear a latched fault or stop; assistance restarts from LoA 0
struct SelectDevice {
  std::string id;
};
struct SetSimActivity {  // local simulation only
  std::string name;
};
struct CalibrateImus {};  // quiet-standing calibration: the participant stands still
struct InjectSimFault {   // local simulation only: show what a fault looks like
  controller::Fault fault = controller::Fault::kImuStaleLeft;
};
// Assistance.
struct StartAssistance {};
struct StopAssistance {};  // ramp the level of assistance down to 0 at the maximum rate
struct SetLoaTarget {
  double target = 0.0;      // [0, 1]
  double rate_per_s = 0.0;  // [1/s]
};
struct StartAutoRamp {
  double target_Nm = 22.0;  // peak extension torque to reach, either side
  double rate_per_s = 0.01;
};
struct CancelAutoRamp {};
// Parameters.
struct SetDraftParam {
  controller::ParamId id{};
  double value = 0.0;  // SI, already validated by the field
};
struct DiscardDraft {};
struct ApplyDraft {
  std::string note;  // the participant's feedback that led to this change
};
struct RevertToVersion {
  int version = 0;  // load this version into the draft and apply it
};
// Participant and session.
struct SelectParticipant {
  std::string code;
};
struct CreateParticipant {
  std::string code;
  double body_mass_kg = 70.0;
  double height_m = 1.70;
};
struct StartSession {
  enum class Kind : std::uint8_t { kAcclimation, kRefinement };
  Kind kind = Kind::kAcclimation;  // recorded with the session
};
struct EndSession {};
struct AddNote {
  std::string text;
};
struct ExportSession {
  int session = 0;  // 0: the current (or last) session
};
struct ReviewSession {
  int session = 0;  // a past session to show in the log panel; 0: back to the live log
};
// Presentation that needs the backend (a new font atlas).
struct SetFontScale {
  float scale = 1.0f;
};
}  // namespace intent

using Intent = std::variant<
    intent::EStop, intent::ClearFault, intent::SelectDevice, intent::SetSimActivity,
    intent::InjectSimFault, intent::CalibrateImus, intent::StartAssistance, intent::StopAssistance,
    intent::SetLoaTarget, intent::StartAutoRamp, intent::CancelAutoRamp, intent::SetDraftParam,
    intent::DiscardDraft, intent::ApplyDraft, intent::RevertToVersion, intent::SelectParticipant,
    intent::CreateParticipant, intent::StartSession, intent::EndSession, intent::AddNote,
    intent::ExportSession, intent::ReviewSession, intent::SetFontScale>;

struct UiIntents {
  std::vector<Intent> items;
  template <class T>
  void Push(T&& t) {
    items.emplace_back(std::forward<T>(t));
  }
  void Clear() { items.clear(); }
  // The first intent of type T, or nullptr (tests).
  template <class T>
  const T* Find() const {
    for (const auto& i : items)
      if (const T* p = std::get_if<T>(&i)) return p;
    return nullptr;
  }
};

}  // namespace exotune::ui
