// The daemon's end of the DDS link (app/link): DeviceRuntime behind link::CommandSink,
// and the thread that carries telemetry and status from the runtime's lock-free queue
// to LinkServer (the real-time loop never calls DDS).
//
//   exotune::runtime::RuntimeLinkSink sink(&runtime);
//   exotune::link::LinkServer server(options, sink);  // initial_params_version must be
//                                                     // RuntimeConfig::params_version
//   exotune::runtime::TelemetryBridge bridge(&runtime, &server);  // starts its thread
//
// Commands: LinkServer validates them (link::ValidateCommand) and calls Apply() on its
// cmd thread; the runtime applies each whole at a tick boundary or refuses it, and the
// verdict is what the ack says. E-stop (OnEstop) and console presence (FreezeRamp) are
// wait-free flags the loop reads at the next tick.
#pragma once

#include <atomic>
#include <exotune/link/server.hpp>
#include <string>
#include <thread>

#include "runtime/device_runtime.hpp"

namespace exotune::runtime {

class RuntimeLinkSink final : public link::CommandSink {
 public:
  explicit RuntimeLinkSink(DeviceRuntime* rt) : rt_(rt) {}
  void OnEstop() noexcept override { rt_->EStop(); }
  link::LoopVerdict Apply(const link::LoopCommand& cmd) override;
  void OnConsolePresence(bool present) noexcept override;

 private:
  DeviceRuntime* rt_;
  std::atomic<bool> had_console_{false};
};

// What a runtime state is on the link.
link::DeviceState ToLinkState(RunState s);
link::Reason ToLinkReason(Reason r);
link::TelemetrySample ToLinkTelemetry(const TelemetryRecord& r);
link::DeviceStatus ToLinkStatus(const RuntimeStatus& s);

class TelemetryBridge {
 public:
  // Starts the thread: each tick's telemetry written the moment the loop queues it
  // (it sleeps on DeviceRuntime::telemetry_ready()), status every 10 ms.
  // `firmware`: what the status reports as the firmware profile (e.g. "ak80-9 (simulated)").
  // `fifo_priority` > 0: the thread asks for SCHED_FIFO at that priority (by default 50,
  // below the loop's 80), so that the machine's other work does not delay the telemetry
  // (under load its wake-up was most of the link bench's tail, app/link/README.md
  // "Measured"); refused (no CAP_SYS_NICE / rtprio): it stays a normal thread and
  // realtime() says so. 0: a normal thread.
  static constexpr int kDefaultFifoPriority = 50;
  TelemetryBridge(DeviceRuntime* rt, link::LinkServer* server, std::string firmware = {},
                  int fifo_priority = kDefaultFifoPriority);
  ~TelemetryBridge();
  // Whether the thread got SCHED_FIFO (known once the thread has started).
  bool realtime() const { return realtime_.load(); }

 private:
  DeviceRuntime* rt_;
  link::LinkServer* server_;
  std::string firmware_;
  int fifo_priority_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> realtime_{false};
  std::thread thread_;
};

}  // namespace exotune::runtime
