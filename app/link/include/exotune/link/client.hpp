// The console side of the link: LinkClient (issue 5 "console-side client library").
//
//   LinkClient client({.link = opts});                  // joins the domain, starts "rx"
//   for (const DeviceInfo& d : client.Devices()) ...    // discovery: id, state, participant
//   auto d = client.Device("exo-01");                    // snapshot: status + applied params
//   const TelemetryRing* t = client.Telemetry("exo-01"); // ring buffer, filled by rx
//   Outcome o = client.Start("exo-01");                  // send and await the ack
//
// A device is `alive` while its status and telemetry writers are alive and data keeps
// coming; it is marked lost within 1 s of a kill -9, a crash or a cut link (liveliness
// lease, and no data for stale_after), and commands to a lost device are refused at once
// (the console never pretends). When it comes back, transient-local status and applied
// parameters arrive first: the snapshot resynchronises by itself.
//
// Thread safety: every method may be called from any thread.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "exotune/link/options.hpp"
#include "exotune/link/types.hpp"

namespace exotune::link {

enum class ClientRole : std::uint8_t {
  kConsole,   // reads everything, sends commands
  kObserver,  // reads telemetry and status only (its permissions allow nothing else)
};

struct ClientOptions {
  LinkOptions link;
  ClientRole role = ClientRole::kConsole;
  std::string console_id;                     // "" = "console-<random hex>" (unique per instance)
  std::size_t telemetry_capacity = 250 * 60;  // samples kept per device (60 s at 250 Hz)
  // A device that sent neither status nor telemetry for this long is marked lost even
  // before its DDS lease ends (status comes at 10 Hz, telemetry at 250 Hz).
  std::chrono::milliseconds stale_after{600};
  // How long the conveniences (Start, Stop, Estop, ...) wait for an ack when the call
  // names no timeout. Tests on a loaded machine wait longer than a console does.
  std::chrono::milliseconds command_timeout{1000};
};

// Telemetry of one device: a fixed ring, newest last. Filled on Cyclone's receive thread
// (the telemetry reader's listener).
class TelemetryRing {
 public:
  explicit TelemetryRing(std::size_t capacity);
  struct Stats {
    std::uint64_t received = 0;
    std::uint64_t lost = 0;  // gaps in the device's tick counter
    std::uint64_t first_seq = 0, last_seq = 0;
  };
  // Copies up to n newest samples (oldest first) into *out; returns how many.
  std::size_t CopyLatest(std::size_t n, std::vector<TelemetrySample>* out) const;
  // Samples with seq > after_seq (oldest first), at most the ring's content.
  std::size_t CopySince(std::uint64_t after_seq, std::vector<TelemetrySample>* out) const;
  Stats stats() const;
  std::size_t capacity() const;
  void Push(const TelemetrySample& s);  // the receive thread

 private:
  struct Impl;
  std::shared_ptr<Impl> impl_;
};

struct DeviceInfo {
  std::string device_id;
  bool alive = false;
  std::string lost_reason;  // why alive is false ("" while alive)
  DeviceStatus status;      // last status received
  bool have_params = false;
  AppliedParams params;                               // last applied parameter set received
  std::chrono::steady_clock::time_point last_seen{};  // last status or telemetry
  std::chrono::steady_clock::time_point lost_at{};    // when alive became false
};

// The result of a command.
struct Outcome {
  enum class Status : std::uint8_t {
    kAcked,       // the device answered: see ack (accepted or rejected, with reason)
    kTimeout,     // no answer in time; the command may still arrive (see TakeLateAcks)
    kDeviceLost,  // refused locally: the device is not alive
    kNotAllowed,  // refused locally: this client may not command (observer)
    kSendFailed,  // DDS refused the write
  };
  Status status = Status::kTimeout;
  Ack ack;
  double rtt_ms = 0.0;  // send -> ack
  std::string detail;
  bool accepted() const { return status == Status::kAcked && ack.accepted(); }
};
std::string_view ToString(Outcome::Status s);

class LinkClient {
 public:
  explicit LinkClient(const ClientOptions& options);  // throws std::runtime_error
  ~LinkClient();
  LinkClient(const LinkClient&) = delete;
  LinkClient& operator=(const LinkClient&) = delete;

  const std::string& console_id() const;

  // Discovery: every device seen on the domain (alive or lost), by id.
  std::vector<DeviceInfo> Devices() const;
  std::optional<DeviceInfo> Device(const std::string& device_id) const;
  // Waits until pred(device) holds (polling the snapshot every 5 ms) or the timeout.
  bool WaitFor(const std::string& device_id, const std::function<bool(const DeviceInfo&)>& pred,
               std::chrono::milliseconds timeout) const;
  // The device's telemetry ring (created on its first sample), or nullptr.
  const TelemetryRing* Telemetry(const std::string& device_id) const;
  // Called for every telemetry sample, with the local receive time (CLOCK_MONOTONIC us;
  // on one host comparable to t_sample_us), on Cyclone's receive thread, the moment the
  // sample is delivered: keep it short and do not call the link from it (a slow callback
  // delays every sample of this participant). For the bench and tests.
  void SetTelemetryCallback(
      std::function<void(const std::string& device_id, const TelemetrySample&, std::uint64_t)> cb);

  // Sends a command and waits for its ack. request_id 0 = a new one; console_id and
  // t_sent_us are filled in. Resending the same Command (same request_id) is a retry:
  // the device answers again and never applies it twice.
  Outcome SendAndWait(Command cmd, std::chrono::milliseconds timeout);
  std::uint64_t NextRequestId();
  // Acks that arrived after their SendAndWait timed out (none is lost silently).
  std::vector<Ack> TakeLateAcks();

  // Conveniences over SendAndWait (no timeout given: ClientOptions::command_timeout).
  using ms = std::chrono::milliseconds;
  using Timeout = std::optional<ms>;
  Outcome Start(const std::string& dev, Timeout timeout = std::nullopt);
  Outcome Stop(const std::string& dev, Timeout timeout = std::nullopt);
  Outcome Estop(const std::string& dev, Timeout timeout = std::nullopt);
  Outcome ClearFault(const std::string& dev, Timeout timeout = std::nullopt);
  // Quiet-standing IMU calibration (the participant stands still; refused while
  // assisting). Its result comes in the status (calibration, imu_offset_rad).
  Outcome Calibrate(const std::string& dev, Timeout timeout = std::nullopt);
  Outcome SetLoa(const std::string& dev, double target, double rate_per_s,
                 Timeout timeout = std::nullopt);
  Outcome SetParticipant(const std::string& dev, const std::string& code, double body_mass_kg,
                         Timeout timeout = std::nullopt);
  // A whole set based on `based_on_version` (the version the console saw).
  Outcome SetParams(const std::string& dev, const controller::ParamSet& p,
                    std::uint64_t based_on_version, Timeout timeout = std::nullopt);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace exotune::link
