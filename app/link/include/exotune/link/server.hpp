// The device side of the link: LinkServer, and the loop's end of the command path.
//
// Wiring in the daemon (app/link/README.md "Wiring the daemon"):
//
//   exotune::link::LoopInbox inbox;                       // CommandSink for the loop
//   exotune::link::LinkServer server(server_options, inbox);  // starts its DDS threads
//   // RT loop, every tick:
//   if (inbox.TakeEstop()) { zero torque now; latch Fault::kEstop; }
//   if (const LoopCommand* c = inbox.PendingCommand()) inbox.Complete(apply(*c));
//   controller.FreezeRamp(inbox.console_lost());
//   ... Tick ...
//   server.PushTelemetry(sample);   // wait-free, never blocks on DDS
//   server.UpdateStatus(status);    // wait-free
//
// Threads: LinkServer owns three: "rx" takes commands from DDS (e-stop is handled right
// there, never queued), "cmd" validates and applies the others one at a time through
// the CommandSink, "tx" publishes telemetry, status and the applied parameters. The RT
// thread never calls DDS; it only touches LoopInbox and the two lock-free mailboxes.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <exotune/controller/params.hpp>
#include <functional>
#include <memory>
#include <string>

#include "exotune/link/options.hpp"
#include "exotune/link/spsc_queue.hpp"
#include "exotune/link/types.hpp"
#include "exotune/link/validation.hpp"

namespace exotune::link {

// Where validated commands go. Implemented by LoopInbox (the usual case) or by a test.
class CommandSink {
 public:
  virtual ~CommandSink() = default;
  // An e-stop arrived. Called on the rx thread the moment it is taken from DDS, before
  // any queued command. Must be wait-free (set a flag); takes effect at the next tick.
  virtual void OnEstop() noexcept = 0;
  // A validated command (never kEstop). Called on the cmd thread, one at a time. Apply it
  // whole at a tick boundary or not at all, and say which. May block up to ~100 ms.
  virtual LoopVerdict Apply(const LoopCommand& cmd) = 0;
  // The commanding console came (true) or was lost (false: liveliness expired, kill -9,
  // cut link). Called on the rx thread. Must be wait-free.
  virtual void OnConsolePresence(bool present) noexcept = 0;
};

// The RT loop's end: a single command slot (commands are applied one at a time, so the
// ack tells the truth), an e-stop counter and the console's presence.
// @note The loop-side methods are wait-free and allocation-free (real-time safe).
class LoopInbox final : public CommandSink {
 public:
  // apply_timeout: how long Apply waits for the loop to take a command before
  // withdrawing it (then the ack says kLoopTimeout and the command is NOT applied).
  explicit LoopInbox(std::chrono::milliseconds apply_timeout = std::chrono::milliseconds(100));

  // --- RT thread, at a tick boundary ---
  // True once for every e-stop received since the last call.
  bool TakeEstop() noexcept;
  // The pending command, claimed for this tick, or nullptr. After a non-null return the
  // loop must call Complete() in the same tick.
  const LoopCommand* PendingCommand() noexcept;
  void Complete(const LoopVerdict& v) noexcept;
  // A console had control and is now gone: hold the level, freeze the ramp, report it.
  bool console_lost() const noexcept { return console_lost_.load(std::memory_order_acquire); }
  bool console_present() const noexcept { return console_present_.load(std::memory_order_acquire); }

  // --- CommandSink (link threads) ---
  void OnEstop() noexcept override;
  LoopVerdict Apply(const LoopCommand& cmd) override;
  void OnConsolePresence(bool present) noexcept override;

 private:
  enum : std::uint32_t { kEmpty = 0, kPending = 1, kClaimed = 2, kDone = 3 };
  std::chrono::milliseconds apply_timeout_;
  std::atomic<std::uint32_t> estops_received_{0};
  std::uint32_t estops_taken_ = 0;  // RT thread only
  std::atomic<std::uint32_t> state_{kEmpty};
  LoopCommand slot_{};
  LoopVerdict verdict_{};
  std::atomic<bool> console_present_{false};
  std::atomic<bool> console_lost_{false};
};

struct ServerOptions {
  LinkOptions link;
  std::string device_id;  // the key of every topic; 1-32 characters
  // The parameter set the device starts with and its version (from the profile).
  controller::ParamSet initial_params = controller::ParamSet::Defaults();
  std::uint64_t initial_params_version = 1;
  // The device's ceiling on the level of assistance (DeviceView::loa_max).
  double loa_max = 1.0;
  // Status is published at this period, and at once when the state, fault, LoA target,
  // parameter version or console presence change.
  std::chrono::milliseconds status_period{100};
  // Flood control per console: a token bucket. Stop and e-stop are never limited.
  int rate_limit_burst = 20;
  double rate_limit_per_s = 20.0;
  // Commands waiting for the cmd thread; beyond this they are refused as kBusy.
  std::size_t command_queue_limit = 32;
  // Bench only: flush telemetry every N samples with Cyclone's write batching (1: off).
  int telemetry_batch = 1;
  // Called with every ack the device sends (the daemon's --command-log audit trail), on
  // the rx or cmd thread, after the ack is written. Must be thread-safe and quick.
  std::function<void(const Ack&)> on_ack;
};

class LinkServer {
 public:
  using TelemetryQueue = SpscQueue<TelemetrySample, 1024>;  // about 4 s at 250 Hz

  // Joins the domain, creates the topics and starts the threads. Throws
  // std::runtime_error (security refused, permissions, bad device id).
  LinkServer(const ServerOptions& options, CommandSink& sink);
  // Stops the threads and leaves the domain (consoles see the device go).
  ~LinkServer();
  LinkServer(const LinkServer&) = delete;
  LinkServer& operator=(const LinkServer&) = delete;

  // --- RT thread (wait-free, no allocation, never calls DDS) ---
  // Queues one tick's telemetry and wakes the tx thread. False when the queue is full
  // (counted in Status.telemetry_dropped).
  bool PushTelemetry(const TelemetrySample& s) noexcept;
  // The loop's latest status (call every tick or on change); wakes the tx thread.
  void UpdateStatus(const DeviceStatus& s) noexcept;

  // --- a non-real-time producer thread (it calls DDS) ---
  // Writes one sample now, in the caller's thread, instead of queueing it for the tx
  // thread: one thread wake-up fewer on the telemetry path, for a producer that already
  // is a thread of its own (the daemon's TelemetryBridge, app/link/README.md "Measured").
  // Samples from here and from PushTelemetry must not be mixed (their order is not
  // defined). Never from the RT thread.
  void PublishTelemetry(const TelemetrySample& s) noexcept;

  // --- any thread ---
  struct Stats {
    std::uint64_t telemetry_published = 0;
    std::uint64_t telemetry_dropped = 0;
    std::uint64_t status_published = 0;
    std::uint64_t commands_accepted = 0;
    std::uint64_t commands_rejected = 0;
    std::uint64_t duplicates = 0;
  };
  Stats stats() const;
  const std::string& device_id() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace exotune::link
