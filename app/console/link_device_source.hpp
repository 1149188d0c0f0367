// The console's device source over the network: the link library's LinkClient (DDS,
// app/link) talking to `exotune-controller` (issue 7: the console talks to one
// exoskeleton through the link library).
//
//   LinkDeviceSource device({.link = {.domain_id = 0, .security = files}});
//   device.Discover();           // every device on the domain, with its state
//   device.Select("exo-01");     // the one this console drives
//   device.Send(cmd);            // returns at once; the ack arrives in a later Poll
//
// Commands go out on worker threads (SendAndWait blocks for the ack): e-stop on its
// own, so it never queues behind another command; the rest in order on a second one.
// A command to a device that is lost, or that gets no answer in time, is answered
// locally as refused with the reason ("device lost", "no answer in 1.5 s: it may still
// arrive"): the console never pretends. Acks that arrive after their timeout are
// reported as such.
//
// Times: telemetry and status carry the device's CLOCK_MONOTONIC; the source turns it
// into seconds since the first sample it saw, continued across a device restart, so
// the traces stay monotonic.
//
// Parameter versions: the device counts the sets it applied (1, 2, ...); the console
// counts profile versions per participant. The source remembers which device version
// each accepted apply became and reports the profile version through
// DeviceStatus::applied_version (0 while the device runs a set this console did not
// send).
#pragma once

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <exotune/link/client.hpp>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "device_source.hpp"

namespace exotune::console {

class LinkDeviceSource final : public DeviceSource {
 public:
  struct Options {
    link::ClientOptions client;
    std::chrono::milliseconds ack_timeout{1500};
  };
  explicit LinkDeviceSource(const Options& options);  // throws std::runtime_error
  ~LinkDeviceSource() override;

  std::vector<ui::DeviceInfo> Discover() override;
  bool Select(const std::string& id) override;
  void Send(const DeviceCommand& cmd) override;
  void Poll(double now_s, std::vector<ui::TelemetrySample>* telemetry, DeviceStatus* status,
            std::vector<CommandAck>* acks) override;
  std::string Label() const override;
  bool simulated() const override;

  // Waits until the device `id` has been discovered and is alive (for --device).
  bool WaitForDevice(const std::string& id, std::chrono::milliseconds timeout) const;
  const std::string& console_id() const { return client_->console_id(); }

  // Conversions (public for the tests).
  static ui::TelemetrySample ToUiSample(const link::TelemetrySample& s, double t_s);
  static ui::DeviceState ToUiState(const link::DeviceInfo& d);

 private:
  struct Job {
    DeviceCommand cmd;
    std::string device_id;
    std::uint64_t based_on_version = 0;
  };
  void Worker(std::deque<Job>* queue);
  CommandAck Execute(const Job& job);
  double DeviceTime(std::uint64_t t_us);

  Options opts_;
  std::unique_ptr<link::LinkClient> client_;
  std::string selected_;
  std::uint64_t last_seq_ = 0;
  bool have_seq_ = false;
  // Device time -> console seconds (see the header comment).
  bool have_t0_ = false;
  std::uint64_t t0_us_ = 0;
  double t_offset_s_ = 0.0, last_t_s_ = 0.0;
  std::vector<link::TelemetrySample> raw_;
  // Last known device parameter version (for based_on_version) and the profile
  // version each device version became.
  std::uint64_t device_version_ = 0;
  std::map<std::uint64_t, int> profile_of_device_version_;
  // Rate from the status' tick counter.
  std::uint64_t rate_ticks_ = 0, rate_t_us_ = 0;
  double loop_hz_ = 0.0;

  mutable std::mutex mu_;
  std::condition_variable cv_;
  bool stop_ = false;
  std::deque<Job> estops_, commands_;
  std::vector<CommandAck> done_;
  std::map<std::uint64_t, DeviceCommand> waiting_late_;  // link request id -> command
  std::map<std::uint64_t, int> version_of_request_;      // link request id -> profile version
  std::thread estop_thread_, command_thread_;
};

}  // namespace exotune::console
