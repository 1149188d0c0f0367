// The console's composition root, without any window: fills the ConsoleModel from a
// DeviceSource and a RecordStore, and executes the views' UiIntents through them.
// main.cpp adds a render backend and (offscreen) a script runner around it; tests
// drive it directly.
#pragma once

#include <cstdint>
#include <exotune/controller/evaluator.hpp>
#include <exotune/ui/intents.hpp>
#include <exotune/ui/model.hpp>
#include <exotune/ui/views.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "device_source.hpp"
#include "record_store.hpp"

namespace exotune::console {

// Raise the level of assistance until the peak extension torque reaches a target.
// Ramps only while strides are seen (a participant standing still gets no rising
// torque to judge by), then holds the level at which the target was reached.
class AutoRamp {
 public:
  void Start(double target_Nm, double rate_per_s, double now_s);
  void Cancel() { phase_ = ui::AssistanceView::AutoRamp::kOff; }
  // Returns the LoA request to send, if any. `recent_peak_Nm`: the largest extension
  // torque of either side over the last 2 s; `stride_age_s`: time since the last
  // completed stride of either side.
  struct Request {
    double target, rate_per_s;
  };
  std::optional<Request> Update(double now_s, double loa, double recent_peak_Nm,
                                double stride_age_s);
  ui::AssistanceView::AutoRamp phase() const { return phase_; }
  const std::string& status() const { return status_; }
  double target_Nm() const { return target_Nm_; }

  static constexpr double kStrideGap_s = 3.0;  // no stride for longer: pause the ramp

 private:
  ui::AssistanceView::AutoRamp phase_ = ui::AssistanceView::AutoRamp::kOff;
  double target_Nm_ = 22.0, rate_ = 0.01;
  bool paused_ = false;
  bool sent_ = false;
  std::string status_;
};

struct PreviewOptions {
  double loa = 0.3;  // level the preview evaluates at (the evaluator's default)
  int strides = 4;
  int warmup_strides = 1;
};

class ConsoleApp {
 public:
  ConsoleApp(DeviceSource& device, RecordStore& store,
             const std::vector<controller::NormativeActivity>& normative,
             PreviewOptions preview = {});

  // Advance to `now_s`: poll the device, fill the model, run the auto-ramp, time out
  // unanswered applies, refresh the preview if the draft changed.
  void Update(double now_s);
  // Execute what the views asked for this frame.
  void Execute(const ui::UiIntents& intents);

  ui::ConsoleModel& model() { return model_; }
  const ui::ConsoleModel& model() const { return model_; }
  ui::ViewState& view() { return view_; }
  // Values for scripts (wait_until / expect); nullopt for an unknown name.
  std::optional<double> Query(std::string_view name) const;
  float pending_font_scale() const { return font_scale_request_; }
  void clear_font_scale_request() { font_scale_request_ = 0.0f; }

  static constexpr double kApplyTimeout_s = 2.0;

 private:
  void Handle(const ui::Intent& i);
  // Log to the session log and, during a session, record in the store.
  void Event(std::string kind, std::string text, ui::LogEntry::Level level,
             EventDetail detail = {});
  // Record in the store only (during a session); the session log already says it.
  void Record(std::string kind, std::string text, EventDetail detail = {});
  void Export(int session);  // 0: the current (or last) session
  void RefreshSessions();
  void Review(int session);  // 0: back to the live log
  std::uint64_t Send(DeviceCommand cmd);
  void SendParams(const controller::ParamSet& p, std::string note, std::string kind);
  void OnAck(const CommandAck& ack);
  void LoadParticipant(const std::string& code);
  void RefreshPreview(bool applied_changed);
  double RecentPeakExtension_Nm() const;

  DeviceSource& device_;
  RecordStore& store_;
  PreviewOptions preview_opts_;
  std::vector<controller::PreparedActivity> prepared_;
  ui::ConsoleModel model_;
  ui::ViewState view_;
  AutoRamp auto_ramp_;
  std::uint64_t next_request_ = 1;
  int session_ = 0;
  int last_session_ = 0;  // the session to export once it has ended
  struct InFlight {
    std::uint64_t id = 0;
    controller::ParamSet params;
    int version = 0, parent = 0;
    std::string note, kind;
    double sent_s = 0;
  };
  std::optional<InFlight> apply_;
  controller::ParamSet preview_draft_, preview_applied_;
  bool preview_valid_ = false;
  double last_status_s_ = 0.0, last_poll_s_ = 0.0, last_discover_s_ = 0.0;
  double estop_pressed_s_ = -1e9;  // when this console last pressed STOP
  controller::Fault last_fault_ = controller::Fault::kNone;
  int last_strides_[2] = {0, 0};
  double last_stride_s_ = -1e9;
  float font_scale_request_ = 0.0f;
  std::vector<ui::TelemetrySample> scratch_;
  std::vector<CommandAck> acks_;
};

// A readable name for a normative file stem ("bovi2011_adult_stair_ascent" -> "Stair ascent").
std::string ActivityLabel(const std::string& stem);

}  // namespace exotune::console
