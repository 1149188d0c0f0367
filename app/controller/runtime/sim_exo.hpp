// The simulated exoskeleton (`exotune-controller --sim`): the wearer's scenario, two
// simulated AK80-9s on an in-process CAN bus and three simulated GX5s behind serial
// ports, all speaking the real bytes, so the daemon runs exactly the code it runs on
// the hardware (device/README.md, app/controller/README.md).
//
// Time: Advance(now_us) brings the world to the host time now_us (CLOCK_MONOTONIC, or a
// test's clock). The motors answer the frames that arrived and integrate over the
// elapsed time; the IMUs stream every sample due up to now (at `imu_rate_hz`, half a
// sample period out of phase with the loop by default, so a tick with a little jitter
// still finds exactly one new sample). The daemon calls Advance at the start of every
// tick (DeviceRuntime's SimHook), so the simulation is deterministic for a given
// sequence of tick times.
//
// IMU signals (evaluator.cpp's model, as real MIP packets):
//   thigh: pitch = thigh angle + mounting error; specific force in the thigh frame
//          x (anterior normal) = r*thigh'' + g*sin(thigh) + strike transient + noise,
//          z (along the thigh, down) = -g*cos(thigh) - r*thigh'^2, rotated into the
//          tilted IMU frame; gyro y = thigh'.
//   torso: pitch = -(forward lean) + mounting error; specific force g + pelvis landing
//          transient + noise along the world vertical.
//   strike transient: A exp(-t/10 ms) sin(2 pi 30 Hz t) after each heel strike.
// Motors follow the hip (thigh + torso) with their mounting sign; the wearer's
// biological moment is the normative moment * mass minus the exoskeleton torque
// actually delivered (after the motor's lag and limits), as in the paper's analysis.
//
// Faults: scheduled in the scenario, or injected at run time with Inject() (thread-
// safe; applied at the next Advance).
//
// Thread safety: Advance and Moments on one thread; Inject and truth() from any.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <vector>

#include "exotune/device/sim/sim_ak80.hpp"
#include "exotune/device/sim/sim_imu_port.hpp"
#include "exotune/device/sim/virtual_can_bus.hpp"
#include "runtime/device_runtime.hpp"
#include "runtime/scenario.hpp"

namespace exotune::runtime {

struct SimExoConfig {
  double imu_rate_hz = 250.0;
  double imu_phase = 0.5;  // sample instants at (k + phase) / rate after the start
  // What the simulated GX5s answer to Get Base Rate [Hz]. Both 1 kHz, so --sim runs at
  // every loop rate that divides 1000; a GX5-25's filter base rate is 500 Hz, which
  // limits the hardware to rates that divide 500 (app/controller/README.md). The
  // simulated IMUs stream at imu_rate_hz (the daemon sets it to the loop rate).
  std::uint16_t imu_base_rate_hz = 1000;
  std::uint16_t filter_base_rate_hz = 1000;
  std::array<int, 2> motor_ids = {1, 2};
  std::array<double, 2> motor_sign = {1.0, -1.0};  // motor = sign * hip (mirrored mounting)
  // Mounting errors of the IMUs (left, right, torso) [rad]: what calibration removes.
  std::array<double, 3> mount_error_rad = {0.05, -0.035, 0.06};
  double thigh_imu_radius_m = 0.25;
  double accel_noise_mps2 = 1.0;  // thigh; the torso gets half
  double angle_noise_rad = 0.0005;
  double gyro_noise_rad_s = 0.005;
  bool noise = true;
};

// What the simulator knows that the daemon does not: for telemetry and tests.
struct SimTruth {
  double t_s = 0.0;
  int segment = -1;
  std::array<double, 2> hip_rad{}, hip_vel_rad_s{};
  std::array<double, 2> normative_moment_Nm{};  // moment per kg * mass
  std::array<double, 2> exo_torque_Nm{};        // delivered by the motor, flexion positive
  std::array<double, 2> bio_moment_Nm{};        // normative - exo
  std::array<double, 2> motor_temp_C{};
  std::uint32_t active_faults = 0;  // bit per FaultKind
};

class SimExoskeleton final : public SimHook {
 public:
  SimExoskeleton(Scenario scenario, const device::ak80::FirmwareProfile& profile,
                 const SimExoConfig& config = {});

  device::CanBus* host_can() { return host_; }
  device::SerialPort* imu_port(int i) { return ports_[std::size_t(i)].get(); }
  // The devices as the runtime sees them (this object is the SimHook).
  DeviceSet devices() { return {host_, {ports_[0].get(), ports_[1].get(), ports_[2].get()}, this}; }
  // Another endpoint on the bus that sees every frame (tests read the commands sent).
  device::sim::VirtualCanBus::Endpoint* ConnectSniffer() { return bus_.Connect(); }

  void Advance(std::uint64_t now_us) override;
  // truth()'s moments as of the last Advance, without its lock (Advance's thread only).
  SimMoments Moments() const override { return moments_; }
  // A fault now (at_s is ignored; duration from now).
  void Inject(const ScheduledFault& f);

  SimTruth truth() const;
  const Scenario& scenario() const { return scenario_; }
  double time_s() const { return t_s_; }
  // Host time [us] at which the next IMU sample falls due (0 before the first Advance):
  // when a caller that is not the loop (sim-rig) should advance the world next.
  std::uint64_t next_sample_due_us() const;
  device::sim::SimAk80& motor(int i) { return *motors_[std::size_t(i)]; }
  device::sim::SimImuPort& port(int i) { return *ports_[std::size_t(i)]; }

 private:
  struct Active {
    ScheduledFault f;
    double until_s;
    bool applied = false;
  };
  void StreamImus(double t_s);
  void ApplyFaults(double t_s);
  void SetFault(const ScheduledFault& f, bool on);
  void SendControllerError(std::uint32_t id, std::uint8_t data1);
  device::sim::ImuTruth ImuAt(int i, double t_s, const BodyState& b);
  double Gauss();

  Scenario scenario_;
  SimExoConfig cfg_;
  device::sim::VirtualCanBus bus_;
  device::sim::VirtualCanBus::Endpoint* host_;
  device::sim::VirtualCanBus::Endpoint* controller_ = nullptr;  // sends the error frames
  device::sim::VirtualCanBus::Endpoint* stranger_ = nullptr;    // kCanStranger's node
  const device::ak80::FirmwareProfile* profile_;
  int can_passive_ = 0, can_bus_off_ = 0, stranger_on_ = 0, stranger_id_ = 3;
  std::array<std::unique_ptr<device::sim::SimAk80>, 2> motors_;
  std::array<std::unique_ptr<device::sim::SimImuPort>, 3> ports_;
  bool started_ = false;
  std::uint64_t t0_us_ = 0, last_us_ = 0;
  double t_s_ = 0.0;
  std::uint64_t next_sample_ = 0;  // index of the next IMU sample to stream
  std::size_t next_scheduled_ = 0;
  std::vector<ScheduledFault> scheduled_;
  std::vector<Active> active_;
  std::uint32_t active_mask_ = 0;
  std::array<int, 3> imu_dropout_{}, imu_corrupt_{}, imu_stuck_{};
  std::array<int, 3> imu_corrupt_every_ = {1, 1, 1};
  std::array<device::sim::ImuTruth, 3> last_truth_{};
  std::mutex inject_mu_;
  std::vector<ScheduledFault> injected_;
  std::uint64_t rng_;
  mutable std::mutex truth_mu_;
  SimTruth truth_{};
  SimMoments moments_{};  // Advance's thread only
};

}  // namespace exotune::runtime
