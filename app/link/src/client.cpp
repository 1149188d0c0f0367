#include "exotune/link/client.hpp"

#include <algorithm>
#include <condition_variable>
#include <cstdio>
#include <map>
#include <mutex>
#include <random>
#include <set>
#include <thread>
#include <unordered_map>

#include "convert.hpp"
#include "dds_util.hpp"
#include "trace.hpp"

namespace exotune::link {

using detail::Entity;
using detail::MonotonicUs;
using detail::TopicRole;
using Clock = std::chrono::steady_clock;

std::string_view ToString(Outcome::Status s) {
  switch (s) {
    case Outcome::Status::kAcked:
      return "acked";
    case Outcome::Status::kTimeout:
      return "timeout";
    case Outcome::Status::kDeviceLost:
      return "device_lost";
    case Outcome::Status::kNotAllowed:
      return "not_allowed";
    case Outcome::Status::kSendFailed:
      return "send_failed";
  }
  return "unknown";
}

// --- TelemetryRing -------------------------------------------------------------------

struct TelemetryRing::Impl {
  mutable std::mutex mu;
  std::vector<TelemetrySample> buf;
  std::size_t next = 0;   // where the next sample goes
  std::size_t count = 0;  // valid samples
  Stats stats;
};

TelemetryRing::TelemetryRing(std::size_t capacity) : impl_(std::make_shared<Impl>()) {
  impl_->buf.resize(std::max<std::size_t>(capacity, 1));
}

void TelemetryRing::Push(const TelemetrySample& s) {
  std::lock_guard lock(impl_->mu);
  Impl& m = *impl_;
  if (m.stats.received > 0) {
    if (s.seq > m.stats.last_seq + 1) m.stats.lost += s.seq - m.stats.last_seq - 1;
  } else {
    m.stats.first_seq = s.seq;
  }
  m.stats.last_seq = s.seq;  // a restarted device (seq back to 0) starts a new baseline
  ++m.stats.received;
  m.buf[m.next] = s;
  m.next = (m.next + 1) % m.buf.size();
  m.count = std::min(m.count + 1, m.buf.size());
}

std::size_t TelemetryRing::CopyLatest(std::size_t n, std::vector<TelemetrySample>* out) const {
  std::lock_guard lock(impl_->mu);
  const Impl& m = *impl_;
  n = std::min(n, m.count);
  out->clear();
  out->reserve(n);
  const std::size_t cap = m.buf.size();
  for (std::size_t i = 0; i < n; ++i) out->push_back(m.buf[(m.next + cap - n + i) % cap]);
  return n;
}

std::size_t TelemetryRing::CopySince(std::uint64_t after_seq,
                                     std::vector<TelemetrySample>* out) const {
  std::lock_guard lock(impl_->mu);
  const Impl& m = *impl_;
  out->clear();
  const std::size_t cap = m.buf.size();
  for (std::size_t i = 0; i < m.count; ++i) {
    const TelemetrySample& s = m.buf[(m.next + cap - m.count + i) % cap];
    if (s.seq > after_seq) out->push_back(s);
  }
  return out->size();
}

TelemetryRing::Stats TelemetryRing::stats() const {
  std::lock_guard lock(impl_->mu);
  return impl_->stats;
}

std::size_t TelemetryRing::capacity() const { return impl_->buf.size(); }

// --- LinkClient ------------------------------------------------------------------------

struct LinkClient::Impl {
  Impl(const ClientOptions& o) : opt(o), domain(o.link.domain_id, o.link) {}

  ClientOptions opt;
  detail::DomainRef domain;
  Entity participant;
  Entity t_tel, t_status, t_params, t_cmd, t_ack;
  Entity r_tel, r_status, r_params, r_ack, w_cmd;
  Entity ws, guard;
  std::vector<Entity> conds;
  std::atomic<bool> stop{false};
  std::thread rx;

  mutable std::mutex mu;
  std::condition_variable cv;
  std::map<std::string, DeviceInfo> devices;
  std::map<std::string, std::unique_ptr<TelemetryRing>> rings;
  std::unordered_map<dds_instance_handle_t, std::string> instance_device;
  std::unordered_map<std::uint64_t, std::optional<Ack>> pending;
  std::set<std::uint64_t> late;
  std::vector<Ack> late_acks;
  std::function<void(const std::string&, const TelemetrySample&, std::uint64_t)> tel_cb;
  std::atomic<std::uint64_t> next_rid{0};

  DeviceInfo& Dev(const std::string& id) {
    auto [it, inserted] = devices.try_emplace(id);
    if (inserted) it->second.device_id = id;
    return it->second;
  }

  void MarkAlive(DeviceInfo& d) {
    d.last_seen = Clock::now();
    if (!d.alive) {
      d.alive = true;
      d.lost_reason.clear();
      cv.notify_all();
    }
  }

  void MarkLost(DeviceInfo& d, const std::string& why) {
    if (d.alive) {
      d.alive = false;
      d.lost_reason = why;
      d.lost_at = Clock::now();
      cv.notify_all();
    }
  }

  void NotAlive(const dds_sample_info_t& info, const char* topic) {
    auto it = instance_device.find(info.instance_handle);
    if (it == instance_device.end()) return;
    const char* why = info.instance_state == DDS_NOT_ALIVE_DISPOSED_INSTANCE_STATE
                          ? "disposed"
                          : "writer gone (liveliness lost or left)";
    MarkLost(Dev(it->second), std::string(topic) + ": " + why);
  }

  template <class Msg, class Fn>
  void TakeAll(dds_entity_t reader, const char* topic, Fn&& on_valid) {
    constexpr int kMax = 64;
    void* samples[kMax];
    dds_sample_info_t infos[kMax];
    for (;;) {
      std::fill(std::begin(samples), std::end(samples), nullptr);
      const dds_return_t n = dds_take(reader, samples, infos, kMax, kMax);
      if (n <= 0) return;
      for (dds_return_t i = 0; i < n; ++i) {
        if (infos[i].valid_data) {
          on_valid(*static_cast<const Msg*>(samples[i]), infos[i]);
        } else if (infos[i].instance_state != DDS_ALIVE_INSTANCE_STATE) {
          std::lock_guard lock(mu);
          NotAlive(infos[i], topic);
        }
      }
      dds_return_loan(reader, samples, n);
      if (n < kMax) return;
    }
  }

  // On Cyclone's receive thread (the telemetry reader's data-available listener, which
  // may run before r_tel is assigned: hence the reader as an argument).
  void TakeTelemetry(dds_entity_t reader) {
    TakeAll<exotune_msgs_Telemetry>(
        reader, "telemetry", [&](const exotune_msgs_Telemetry& m, const dds_sample_info_t& i) {
          const std::uint64_t t_rx = MonotonicUs();
          detail::StageTrace::Get().Note("rx", m.seq, t_rx);
          TelemetrySample s;
          detail::FromMsg(m, &s);
          std::function<void(const std::string&, const TelemetrySample&, std::uint64_t)> cb;
          TelemetryRing* ring;
          {
            std::lock_guard lock(mu);
            instance_device[i.instance_handle] = m.device_id;
            auto& r = rings[m.device_id];
            if (!r) r = std::make_unique<TelemetryRing>(opt.telemetry_capacity);
            ring = r.get();
            DeviceInfo& d = Dev(m.device_id);
            // Telemetry alone does not revive a device marked lost: status comes first.
            if (d.alive) d.last_seen = Clock::now();
            cb = tel_cb;
          }
          ring->Push(s);
          if (cb) cb(m.device_id, s, t_rx);
        });
  }

  void RxLoop() {
    while (!stop.load()) {
      dds_waitset_wait(ws.get(), nullptr, 0, DDS_MSECS(20));
      TakeAll<exotune_msgs_Status>(r_status.get(), "status",
                                   [&](const exotune_msgs_Status& m, const dds_sample_info_t& i) {
                                     std::lock_guard lock(mu);
                                     instance_device[i.instance_handle] = m.device_id;
                                     DeviceInfo& d = Dev(m.device_id);
                                     detail::FromMsg(m, &d.status);
                                     MarkAlive(d);
                                     cv.notify_all();
                                   });
      if (r_params) {
        TakeAll<exotune_msgs_AppliedParams>(
            r_params.get(), "params",
            [&](const exotune_msgs_AppliedParams& m, const dds_sample_info_t& i) {
              std::lock_guard lock(mu);
              instance_device[i.instance_handle] = m.device_id;
              DeviceInfo& d = Dev(m.device_id);
              detail::FromMsg(m, &d.params);
              d.have_params = true;
              cv.notify_all();
            });
      }
      if (r_ack) {
        TakeAll<exotune_msgs_Ack>(r_ack.get(), "ack",
                                  [&](const exotune_msgs_Ack& m, const dds_sample_info_t&) {
                                    Ack a;
                                    detail::FromMsg(m, &a);
                                    if (a.console_id != opt.console_id) return;
                                    std::lock_guard lock(mu);
                                    if (auto it = pending.find(a.request_id); it != pending.end()) {
                                      if (!it->second) it->second = a;
                                      cv.notify_all();
                                    } else if (late.count(a.request_id) != 0) {
                                      late_acks.push_back(a);
                                    }
                                  });
      }
      // Stale: nothing for stale_after (a cut link shows here first).
      const auto now = Clock::now();
      std::lock_guard lock(mu);
      for (auto& [id, d] : devices) {
        if (d.alive && now - d.last_seen > opt.stale_after)
          MarkLost(d, "no data for " + std::to_string(opt.stale_after.count()) + " ms");
      }
    }
  }
};

LinkClient::LinkClient(const ClientOptions& options) : impl_(std::make_unique<Impl>(options)) {
  Impl& m = *impl_;
  if (m.opt.console_id.empty()) {
    std::random_device rd;
    char buf[32];
    std::snprintf(buf, sizeof buf, "console-%08x%08x", rd(), rd());
    m.opt.console_id = buf;
  }
  {
    std::random_device rd;
    m.next_rid = (static_cast<std::uint64_t>(rd()) << 32) | 1u;
  }
  m.participant = detail::CreateParticipant(
      options.link, options.role == ClientRole::kConsole ? "exotune-console" : "exotune-observer");
  const dds_entity_t pp = m.participant.get();
  const LinkOptions& lo = options.link;
  m.t_tel = detail::CreateTopic(pp, TopicRole::kTelemetry);
  m.t_status = detail::CreateTopic(pp, TopicRole::kStatus);
  // Telemetry is taken on Cyclone's receive thread, the moment it is delivered (the
  // writer's default QoS gets synchronous delivery): a hand-over to the rx thread
  // through the waitset cost a wake-up, p50 about 50 µs and p99 over 300 µs on this
  // host (app/link/README.md "Measured").
  dds_listener_t* tel_listener = dds_create_listener(&m);
  dds_lset_data_available(tel_listener, [](dds_entity_t reader, void* arg) {
    static_cast<Impl*>(arg)->TakeTelemetry(reader);
  });
  m.r_tel = detail::CreateReader(pp, m.t_tel.get(), TopicRole::kTelemetry, lo, tel_listener);
  dds_delete_listener(tel_listener);
  m.r_status = detail::CreateReader(pp, m.t_status.get(), TopicRole::kStatus, lo);
  if (options.role == ClientRole::kConsole) {
    m.t_params = detail::CreateTopic(pp, TopicRole::kParams);
    m.t_cmd = detail::CreateTopic(pp, TopicRole::kCommand);
    m.t_ack = detail::CreateTopic(pp, TopicRole::kAck);
    m.r_params = detail::CreateReader(pp, m.t_params.get(), TopicRole::kParams, lo);
    m.r_ack = detail::CreateReader(pp, m.t_ack.get(), TopicRole::kAck, lo);
    m.w_cmd = detail::CreateWriter(pp, m.t_cmd.get(), TopicRole::kCommand, lo);
  }
  m.ws = Entity(detail::Check(dds_create_waitset(pp), "dds_create_waitset"));
  m.guard = Entity(detail::Check(dds_create_guardcondition(pp), "dds_create_guardcondition"));
  detail::Check(dds_waitset_attach(m.ws.get(), m.guard.get(), 0), "dds_waitset_attach");
  for (const Entity* r : {&m.r_status, &m.r_params, &m.r_ack}) {  // telemetry: the listener
    if (!*r) continue;
    m.conds.emplace_back(detail::Check(dds_create_readcondition(r->get(), DDS_ANY_STATE),
                                       "dds_create_readcondition"));
    detail::Check(dds_waitset_attach(m.ws.get(), m.conds.back().get(), 1), "dds_waitset_attach");
  }
  m.rx = std::thread([&m] { m.RxLoop(); });
}

LinkClient::~LinkClient() {
  Impl& m = *impl_;
  m.stop.store(true);
  dds_set_guardcondition(m.guard.get(), true);
  if (m.rx.joinable()) m.rx.join();
  m.participant.Reset();
}

const std::string& LinkClient::console_id() const { return impl_->opt.console_id; }

std::vector<DeviceInfo> LinkClient::Devices() const {
  std::lock_guard lock(impl_->mu);
  std::vector<DeviceInfo> out;
  for (const auto& [id, d] : impl_->devices) out.push_back(d);
  return out;
}

std::optional<DeviceInfo> LinkClient::Device(const std::string& device_id) const {
  std::lock_guard lock(impl_->mu);
  auto it = impl_->devices.find(device_id);
  if (it == impl_->devices.end()) return std::nullopt;
  return it->second;
}

bool LinkClient::WaitFor(const std::string& device_id,
                         const std::function<bool(const DeviceInfo&)>& pred,
                         std::chrono::milliseconds timeout) const {
  const auto until = Clock::now() + timeout;
  std::unique_lock lock(impl_->mu);
  for (;;) {
    auto it = impl_->devices.find(device_id);
    if (it != impl_->devices.end() && pred(it->second)) return true;
    if (Clock::now() >= until) return false;
    impl_->cv.wait_for(lock, std::chrono::milliseconds(5));
  }
}

const TelemetryRing* LinkClient::Telemetry(const std::string& device_id) const {
  std::lock_guard lock(impl_->mu);
  auto it = impl_->rings.find(device_id);
  return it == impl_->rings.end() ? nullptr : it->second.get();
}

void LinkClient::SetTelemetryCallback(
    std::function<void(const std::string&, const TelemetrySample&, std::uint64_t)> cb) {
  std::lock_guard lock(impl_->mu);
  impl_->tel_cb = std::move(cb);
}

std::uint64_t LinkClient::NextRequestId() { return impl_->next_rid.fetch_add(1); }

std::vector<Ack> LinkClient::TakeLateAcks() {
  std::lock_guard lock(impl_->mu);
  std::vector<Ack> out;
  out.swap(impl_->late_acks);
  return out;
}

Outcome LinkClient::SendAndWait(Command cmd, std::chrono::milliseconds timeout) {
  Impl& m = *impl_;
  Outcome o;
  if (!m.w_cmd) {
    o.status = Outcome::Status::kNotAllowed;
    o.detail = "an observer may not send commands";
    return o;
  }
  {
    std::lock_guard lock(m.mu);
    auto it = m.devices.find(cmd.device_id);
    if (it == m.devices.end() || !it->second.alive) {
      o.status = Outcome::Status::kDeviceLost;
      o.detail = it == m.devices.end() ? "device not discovered" : it->second.lost_reason;
      return o;
    }
  }
  if (cmd.request_id == 0) cmd.request_id = NextRequestId();
  cmd.console_id = m.opt.console_id;
  cmd.t_sent_us = MonotonicUs();
  {
    std::lock_guard lock(m.mu);
    m.late.erase(cmd.request_id);
    m.pending[cmd.request_id] = std::nullopt;
  }
  exotune_msgs_Command msg{};
  std::vector<exotune_msgs_NamedValue> storage;
  detail::ToMsg(cmd, &msg, &storage);
  const auto t0 = Clock::now();
  // A device found through its status may not be matched yet on the command and ack
  // topics (with security the handshake runs per endpoint): a command written before
  // that is lost, and so is an ack written before our reader matched. Wait for both
  // matches within the timeout, then write (if they never come, the wait for the ack
  // below times out as it would have).
  for (const auto match_until = t0 + timeout; Clock::now() < match_until;) {
    dds_publication_matched_status_t pm{};
    dds_subscription_matched_status_t sm{};
    const bool w_ok =
        dds_get_publication_matched_status(m.w_cmd.get(), &pm) >= 0 && pm.current_count > 0;
    const bool r_ok = !m.r_ack || (dds_get_subscription_matched_status(m.r_ack.get(), &sm) >= 0 &&
                                   sm.current_count > 0);
    if (w_ok && r_ok) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  const dds_return_t rc = dds_write(m.w_cmd.get(), &msg);
  std::unique_lock lock(m.mu);
  if (rc < 0) {
    m.pending.erase(cmd.request_id);
    o.status = Outcome::Status::kSendFailed;
    o.detail = std::string("dds_write: ") + dds_strretcode(rc);
    return o;
  }
  const auto until = t0 + timeout;
  for (;;) {
    auto& slot = m.pending[cmd.request_id];
    if (slot) {
      o.status = Outcome::Status::kAcked;
      o.ack = *slot;
      o.rtt_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
      m.pending.erase(cmd.request_id);
      return o;
    }
    auto it = m.devices.find(cmd.device_id);
    const bool lost = it == m.devices.end() || !it->second.alive;
    if (lost || Clock::now() >= until) {
      m.pending.erase(cmd.request_id);
      m.late.insert(cmd.request_id);
      o.status = lost ? Outcome::Status::kDeviceLost : Outcome::Status::kTimeout;
      o.detail = lost ? "device lost while waiting for the ack; it may still apply it"
                      : "no ack in time; the command may still arrive (late acks)";
      return o;
    }
    m.cv.wait_until(lock, std::min(until, Clock::now() + std::chrono::milliseconds(5)));
  }
}

namespace {
Command Basic(const std::string& dev, CommandKind k) {
  Command c;
  c.device_id = dev;
  c.kind = k;
  return c;
}
}  // namespace

Outcome LinkClient::Start(const std::string& dev, Timeout t) {
  return SendAndWait(Basic(dev, CommandKind::kStart), t.value_or(impl_->opt.command_timeout));
}
Outcome LinkClient::Stop(const std::string& dev, Timeout t) {
  return SendAndWait(Basic(dev, CommandKind::kStop), t.value_or(impl_->opt.command_timeout));
}
Outcome LinkClient::Estop(const std::string& dev, Timeout t) {
  return SendAndWait(Basic(dev, CommandKind::kEstop), t.value_or(impl_->opt.command_timeout));
}
Outcome LinkClient::ClearFault(const std::string& dev, Timeout t) {
  return SendAndWait(Basic(dev, CommandKind::kClearFault), t.value_or(impl_->opt.command_timeout));
}
Outcome LinkClient::Calibrate(const std::string& dev, Timeout t) {
  return SendAndWait(Basic(dev, CommandKind::kCalibrate), t.value_or(impl_->opt.command_timeout));
}
Outcome LinkClient::SetLoa(const std::string& dev, double target, double rate, Timeout t) {
  Command c = Basic(dev, CommandKind::kSetLoa);
  c.loa_target = target;
  c.loa_rate_per_s = rate;
  return SendAndWait(c, t.value_or(impl_->opt.command_timeout));
}
Outcome LinkClient::SetParticipant(const std::string& dev, const std::string& code, double kg,
                                   Timeout t) {
  Command c = Basic(dev, CommandKind::kSetParticipant);
  c.participant_code = code;
  c.body_mass_kg = kg;
  return SendAndWait(c, t.value_or(impl_->opt.command_timeout));
}
Outcome LinkClient::SetParams(const std::string& dev, const controller::ParamSet& p,
                              std::uint64_t based_on, Timeout t) {
  Command c = Basic(dev, CommandKind::kSetParams);
  c.values = ToNamedValues(p);
  c.based_on_version = based_on;
  c.schema_hash = controller::kSchemaHash;
  return SendAndWait(c, t.value_or(impl_->opt.command_timeout));
}

}  // namespace exotune::link
