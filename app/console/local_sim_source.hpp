// A stand-in for the device: the control law running in the console's process, fed
// with the evaluator's prepared normative inputs (walking, stairs, sit-to-stand), with
// a first-order model of the motor's torque response. Labelled "LOCAL SIMULATION" in
// the UI. Replaced by the link client once `exotune-controller --sim` is reachable.
//
// Deterministic: the same commands at the same times give the same telemetry (the
// IMU noise is seeded), so scripted screenshots are stable.
#pragma once

#include <deque>
#include <exotune/controller/controller.hpp>
#include <exotune/controller/evaluator.hpp>
#include <string>
#include <vector>

#include "device_source.hpp"

namespace exotune::console {

class LocalSimSource final : public DeviceSource {
 public:
  // `activities`: normative activities; those named walk_natural, stair_ascent,
  // stair_descent, sit_to_stand and stand_to_sit make the scenarios offered.
  // `params`: the set the simulated device starts with (the designed default profile).
  explicit LocalSimSource(const std::vector<controller::NormativeActivity>& activities,
                          const controller::ParamSet& params = controller::ParamSet::Defaults());

  std::vector<ui::DeviceInfo> Discover() override;
  bool Select(const std::string& id) override;
  void Send(const DeviceCommand& cmd) override;
  void Poll(double now_s, std::vector<ui::TelemetrySample>* telemetry, DeviceStatus* status,
            std::vector<CommandAck>* acks) override;
  std::string Label() const override { return "LOCAL SIMULATION"; }
  bool simulated() const override { return true; }
  std::vector<std::string> SimActivities() const override;
  std::string SimActivity() const override;
  void SetSimActivity(const std::string& name) override;
  void InjectFault(controller::Fault f) override;

  static constexpr double kRateHz = 250.0;
  static constexpr double kAckDelay_s = 0.02;   // what a link round trip might cost
  static constexpr double kMotorLag_s = 0.008;  // measured torque follows the command
  static constexpr double kBlend_s = 0.5;       // activity changes cross-fade inputs

 private:
  struct Scenario {
    std::string name;
    std::vector<controller::ControllerInput> inputs;  // one loop, one per tick
  };
  void Tick();
  CommandAck Execute(const DeviceCommand& cmd);
  controller::ControllerInput NextInput();

  controller::Controller law_;
  std::vector<Scenario> scenarios_;
  std::size_t scenario_ = 0, index_ = 0;
  std::size_t prev_scenario_ = 0, prev_index_ = 0;
  double blend_left_s_ = 0.0;
  bool selected_ = false;
  bool running_ = false;
  int applied_version_ = 0;
  std::uint64_t tick_ = 0;
  double t_s_ = 0.0;
  std::array<double, 2> tau_meas_Nm_{};
  std::uint64_t noise_ = 0x9E3779B97F4A7C15ull;
  controller::ControllerOutput last_{};
  struct Pending {
    double due_s;
    DeviceCommand cmd;
  };
  std::deque<Pending> inbox_;  // commands travelling to the device
  struct Reply {
    double due_s;
    CommandAck ack;
  };
  std::deque<Reply> outbox_;  // acks travelling back
  std::vector<ui::TelemetrySample> produced_;
};

}  // namespace exotune::console
