// Where the console's device data comes from, and where its commands go.
//
// One interface, two sources: LinkDeviceSource (link_device_source.hpp), the DDS client
// talking to `exotune-controller` on the network, which is what a clinician uses; and
// LocalSimSource, a Controller in this process fed with normative kinematics, clearly
// labelled "local simulation", for deterministic screenshot tests. Telemetry, status
// and acks arrive asynchronously: Send returns at once, the answer comes through a
// later Poll.
#pragma once

#include <cstdint>
#include <exotune/controller/fault.hpp>
#include <exotune/controller/params.hpp>
#include <exotune/ui/model.hpp>
#include <string>
#include <vector>

namespace exotune::console {

// The device's view of itself (DESIGN.md section 6: the status topic).
struct DeviceStatus {
  ui::DeviceState state = ui::DeviceState::kDisconnected;
  controller::Fault fault = controller::Fault::kNone;
  controller::Fault limit = controller::Fault::kNone;
  bool running = false;
  double loa = 0.0, loa_target = 0.0, loa_rate_per_s = 0.0, loa_rate_max_per_s = 0.1;
  int applied_version = 0;
  controller::ParamSet applied = controller::ParamSet::Defaults();
  double body_mass_kg = 70.0;
  std::string firmware;
  double loop_hz = 0.0;
  std::uint64_t overruns = 0;
  double t_s = 0.0;  // device time of this status
  ui::DeviceView::Calibration calibration = ui::DeviceView::Calibration::kNone;
  std::string calibration_text;
  // Another console controls the device (its console id; "" when this one does or none
  // is present): from here only Stop and the e-stop are taken.
  std::string controlled_by;
};

struct DeviceCommand {
  enum class Kind : std::uint8_t {
    kStart,
    kStop,        // ramp the level of assistance to 0 at the maximum rate
    kEstop,       // torque to zero at once, latched
    kClearFault,  // assistance restarts from LoA 0
    kSetLoa,
    kSetParams,  // validated whole and applied whole at a tick boundary, or not at all
    kSetBodyMass,
    kCalibrate,  // quiet-standing IMU calibration (refused while assisting)
  };
  Kind kind = Kind::kStart;
  std::uint64_t request_id = 0;
  double loa_target = 0.0, rate_per_s = 0.0;  // kSetLoa
  controller::ParamSet params;                // kSetParams
  int version = 0;                            // kSetParams: profile version it becomes
  double body_mass_kg = 70.0;                 // kSetBodyMass
  std::string participant_code;               // kSetBodyMass: whose mass it is
};

struct CommandAck {
  std::uint64_t request_id = 0;
  DeviceCommand::Kind kind = DeviceCommand::Kind::kStart;
  bool accepted = false;
  std::string reason;  // why refused, or what was adjusted (a clamped rate)
};

class DeviceSource {
 public:
  virtual ~DeviceSource() = default;
  virtual std::vector<ui::DeviceInfo> Discover() = 0;
  virtual bool Select(const std::string& id) = 0;
  // Queue a command; never blocks. Its ack arrives through a later Poll.
  virtual void Send(const DeviceCommand& cmd) = 0;
  // Deliver everything that happened up to `now_s` (console clock): telemetry samples
  // in order, the latest status and any acks. Appends to the vectors.
  virtual void Poll(double now_s, std::vector<ui::TelemetrySample>* telemetry, DeviceStatus* status,
                    std::vector<CommandAck>* acks) = 0;
  // How the UI names the source (e.g. "LOCAL SIMULATION"), and whether it is one.
  virtual std::string Label() const = 0;
  virtual bool simulated() const = 0;
  // Local simulation only.
  virtual std::vector<std::string> SimActivities() const { return {}; }
  virtual std::string SimActivity() const { return {}; }
  virtual void SetSimActivity(const std::string&) {}
  virtual void InjectFault(controller::Fault) {}
};

}  // namespace exotune::console
