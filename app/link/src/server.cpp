#include "exotune/link/server.hpp"

#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <deque>
#include <mutex>
#include <thread>
#include <unordered_map>
#include <vector>

#include "convert.hpp"
#include "dds_util.hpp"
#include "exotune/link/latest_value.hpp"
#include "exotune/link/notifier.hpp"
#include "trace.hpp"

namespace exotune::link {

using detail::Entity;
using detail::MonotonicUs;
using detail::TopicRole;

namespace {

constexpr std::size_t kDedupeMemory = 1024;  // answered requests remembered per device

std::string DedupeKey(const Command& c) {
  return c.console_id + '\x1f' + std::to_string(c.request_id);
}

bool SameGuid(const dds_guid_t& a, const dds_guid_t& b) {
  return std::memcmp(a.v, b.v, sizeof a.v) == 0;
}

}  // namespace

struct LinkServer::Impl {
  static LinkOptions WithDeviceDefaults(LinkOptions l) {
    if (!l.dds_thread_fifo_priority) l.dds_thread_fifo_priority = 50;  // options.hpp
    return l;
  }
  Impl(const ServerOptions& o, CommandSink& s)
      : opt(o),
        sink(s),
        domain(o.link.domain_id, WithDeviceDefaults(o.link)),
        accepted_params(o.initial_params),
        accepted_version(o.initial_params_version) {}

  ServerOptions opt;
  CommandSink& sink;
  detail::DomainRef domain;
  Entity participant;
  Entity t_tel, t_status, t_params, t_cmd, t_ack;
  Entity w_tel, w_status, w_params, w_ack, r_cmd;
  Entity ws, guard, read_cond;
  dds_listener_t* listener = nullptr;

  TelemetryQueue tel_queue;
  LatestValue<DeviceStatus> status_box;
  Notifier wake;
  std::atomic<bool> stop{false};
  std::atomic<bool> status_dirty{true};

  // Shared under mu.
  mutable std::mutex mu;
  DeviceStatus last_status;                                    // last the loop reported
  std::unordered_map<std::string, std::pair<bool, Ack>> seen;  // key -> (answered, ack)
  std::deque<std::string> seen_order;
  Stats stats;
  std::string controlling_console;
  bool console_present = false;
  std::uint64_t last_request_id = 0;

  // Liveliness events from the listener (Cyclone thread) to rx.
  std::mutex live_mu;
  std::vector<std::pair<dds_instance_handle_t, int>> live_events;

  // rx thread only.
  struct Bucket {
    double tokens = 0.0;
    std::uint64_t t_us = 0;
  };
  std::unordered_map<std::string, Bucket> buckets;
  dds_instance_handle_t ctrl_pub = 0;
  dds_guid_t ctrl_pp{};
  bool have_ctrl_pp = false;

  // cmd thread queue.
  std::mutex q_mu;
  std::condition_variable q_cv;
  std::deque<Command> queue;

  // cmd thread only (the version is read by rx for e-stop acks).
  controller::ParamSet accepted_params;
  std::atomic<std::uint64_t> accepted_version{0};

  std::thread rx, cmd, tx;

  void Write(dds_entity_t w, const void* msg) {
    const dds_return_t rc = dds_write(w, msg);
    if (rc < 0) std::fprintf(stderr, "exotune_link: dds_write: %s\n", dds_strretcode(rc));
    if (opt.telemetry_batch > 1) dds_write_flush(w);
  }

  void SendAck(const Ack& a) {
    exotune_msgs_Ack m{};
    detail::ToMsg(a, &m);
    Write(w_ack.get(), &m);
    if (opt.on_ack) opt.on_ack(a);
  }

  Ack MakeAck(const Command& c, AckResult r, Reason reason, std::string text) {
    Ack a;
    a.device_id = opt.device_id;
    a.request_id = c.request_id;
    a.console_id = c.console_id;
    a.kind = c.kind;
    a.result = r;
    a.reason = reason;
    a.text = std::move(text);
    a.t_sent_us = c.t_sent_us;
    a.t_device_us = MonotonicUs();
    return a;
  }

  void Remember(const std::string& key, bool answered, const Ack& a) {
    std::lock_guard lock(mu);
    auto [it, inserted] = seen.insert_or_assign(key, std::make_pair(answered, a));
    (void)it;
    if (inserted) {
      seen_order.push_back(key);
      while (seen_order.size() > kDedupeMemory) {
        seen.erase(seen_order.front());
        seen_order.pop_front();
      }
    }
  }

  void Count(const Ack& a) {
    std::lock_guard lock(mu);
    if (a.accepted()) {
      ++stats.commands_accepted;
      last_request_id = a.request_id;
    } else {
      ++stats.commands_rejected;
    }
    status_dirty.store(true);
  }

  void PublishParams(const controller::ParamSet& p, std::uint64_t version, std::uint64_t rid,
                     std::uint64_t t_us) {
    AppliedParams ap;
    ap.version = version;
    ap.schema_hash = controller::kSchemaHash;
    ap.request_id = rid;
    ap.t_applied_us = t_us;
    ap.values = ToNamedValues(p);
    exotune_msgs_AppliedParams m{};
    std::vector<exotune_msgs_NamedValue> storage;
    detail::ToMsg(opt.device_id, ap, &m, &storage);
    Write(w_params.get(), &m);
  }

  // --- rx: commands from DDS -------------------------------------------------------

  bool TakeToken(const std::string& console) {
    const std::uint64_t now = MonotonicUs();
    auto [it, inserted] = buckets.try_emplace(console);
    Bucket& b = it->second;
    if (inserted) {
      b.tokens = opt.rate_limit_burst;
      b.t_us = now;
    }
    b.tokens = std::min<double>(
        opt.rate_limit_burst,
        b.tokens + opt.rate_limit_per_s * static_cast<double>(now - b.t_us) * 1e-6);
    b.t_us = now;
    if (b.tokens < 1.0) return false;
    b.tokens -= 1.0;
    return true;
  }

  void SetPresence(bool present, const std::string& console) {
    bool changed;
    {
      std::lock_guard lock(mu);
      changed = console_present != present;
      console_present = present;
      if (!console.empty()) controlling_console = console;
    }
    if (changed) {
      sink.OnConsolePresence(present);
      status_dirty.store(true);
      wake.Notify();
    }
  }

  // The sender of a command becomes the controlling console.
  void TouchController(const std::string& console, dds_instance_handle_t pub) {
    if (pub != ctrl_pub) {
      ctrl_pub = pub;
      have_ctrl_pp = false;
      if (dds_builtintopic_endpoint_t* ep = dds_get_matched_publication_data(r_cmd.get(), pub)) {
        ctrl_pp = ep->participant_key;
        have_ctrl_pp = true;
        dds_builtintopic_free_endpoint(ep);
      }
    }
    SetPresence(true, console);
  }

  void HandleLiveliness() {
    std::vector<std::pair<dds_instance_handle_t, int>> events;
    {
      std::lock_guard lock(live_mu);
      events.swap(live_events);
    }
    for (const auto& [h, change] : events) {
      if (change < 0 && h == ctrl_pub && ctrl_pub != 0) {
        SetPresence(false, {});
      } else if (change > 0 && h != ctrl_pub && have_ctrl_pp) {
        // The controlling console's participant is back (a new writer after a cut).
        if (dds_builtintopic_endpoint_t* ep = dds_get_matched_publication_data(r_cmd.get(), h)) {
          const bool same = SameGuid(ep->participant_key, ctrl_pp);
          dds_builtintopic_free_endpoint(ep);
          if (same) {
            ctrl_pub = h;
            SetPresence(true, {});
          }
        }
      } else if (change > 0 && h == ctrl_pub) {
        SetPresence(true, {});
      }
    }
  }

  void OnCommand(const Command& c, dds_instance_handle_t pub) {
    if (c.device_id != opt.device_id) return;  // another device's
    if (c.console_id.empty()) {
      const Ack a = MakeAck(c, AckResult::kRejected, Reason::kBadConsoleId, "console id missing");
      SendAck(a);
      Count(a);
      return;
    }
    // One console controls the device at a time: the one that last commanded it (any
    // command not refused here), while its writer is alive. Another console's stop and
    // e-stop are always taken (anyone at the bench may stop the device) but do not take
    // control; anything else from it is refused until the controlling console is gone.
    const bool stop_or_estop = c.kind == CommandKind::kEstop || c.kind == CommandKind::kStop;
    std::string controller;
    {
      std::lock_guard lock(mu);
      if (console_present && controlling_console != c.console_id) controller = controlling_console;
    }
    if (!controller.empty() && !stop_or_estop) {
      const Ack a = MakeAck(c, AckResult::kRejected, Reason::kControlledElsewhere,
                            "the device is controlled by " + controller +
                                "; from another console only stop and e-stop are taken until "
                                "that console is gone; not applied");
      SendAck(a);
      Count(a);
      return;
    }
    if (controller.empty()) TouchController(c.console_id, pub);
    const std::string key = DedupeKey(c);
    {
      std::unique_lock lock(mu);
      if (auto it = seen.find(key); it != seen.end()) {
        ++stats.duplicates;
        if (!it->second.first) return;  // still being handled: its ack will come
        Ack a = it->second.second;
        lock.unlock();
        a.duplicate = true;
        a.t_sent_us = c.t_sent_us;
        SendAck(a);  // the same answer again; nothing is applied twice
        return;
      }
    }
    if (c.kind == CommandKind::kEstop) {
      sink.OnEstop();  // first, before anything else: never queued
      wake.Notify();
      Ack a =
          MakeAck(c, AckResult::kAccepted, Reason::kOk, "e-stop: zero torque from the next tick");
      a.params_version = accepted_version.load();
      SendAck(a);
      Remember(key, true, a);
      Count(a);
      return;
    }
    if (c.kind != CommandKind::kStop && !TakeToken(c.console_id)) {
      const Ack a = MakeAck(
          c, AckResult::kRejected, Reason::kRateLimited,
          "too many commands: at most " + std::to_string(static_cast<int>(opt.rate_limit_per_s)) +
              " per second (burst " + std::to_string(opt.rate_limit_burst) + "); not applied");
      SendAck(a);
      Count(a);
      return;
    }
    {
      std::lock_guard lock(q_mu);
      if (queue.size() >= opt.command_queue_limit) {
        const Ack a = MakeAck(c, AckResult::kRejected, Reason::kBusy,
                              "device busy: command queue full; not applied");
        SendAck(a);
        Count(a);
        return;
      }
      queue.push_back(c);
    }
    Remember(key, false, Ack{});
    q_cv.notify_one();
  }

  void RxLoop() {
    constexpr int kMax = 64;
    void* samples[kMax];
    dds_sample_info_t infos[kMax];
    while (!stop.load()) {
      dds_waitset_wait(ws.get(), nullptr, 0, DDS_MSECS(20));
      HandleLiveliness();
      for (;;) {
        std::fill(std::begin(samples), std::end(samples), nullptr);
        const dds_return_t n = dds_take(r_cmd.get(), samples, infos, kMax, kMax);
        if (n <= 0) break;
        // E-stops first: a batch that holds one applies it before the others.
        for (int pass = 0; pass < 2; ++pass) {
          for (dds_return_t i = 0; i < n; ++i) {
            if (!infos[i].valid_data) continue;
            const auto* m = static_cast<const exotune_msgs_Command*>(samples[i]);
            const bool is_estop = m->kind == static_cast<std::uint8_t>(CommandKind::kEstop);
            if ((pass == 0) != is_estop) continue;
            Command c;
            detail::FromMsg(*m, &c);
            OnCommand(c, infos[i].publication_handle);
          }
        }
        dds_return_loan(r_cmd.get(), samples, n);
        if (n < kMax) break;
      }
    }
  }

  static void OnLiveliness(dds_entity_t, const dds_liveliness_changed_status_t st, void* arg) {
    auto* self = static_cast<Impl*>(arg);
    std::lock_guard lock(self->live_mu);
    self->live_events.emplace_back(st.last_publication_handle, st.alive_count_change);
  }

  // --- cmd: validate and apply, one at a time --------------------------------------

  void CmdLoop() {
    for (;;) {
      Command c;
      {
        std::unique_lock lock(q_mu);
        q_cv.wait(lock, [&] { return stop.load() || !queue.empty(); });
        if (stop.load()) return;
        c = std::move(queue.front());
        queue.pop_front();
      }
      DeviceView view;
      {
        std::lock_guard lock(mu);
        view.state = last_status.state;
        view.fault = last_status.fault;
      }
      view.params = accepted_params;
      view.params_version = accepted_version;
      view.loa_max = opt.loa_max;
      Verdict v = ValidateCommand(c, view);
      Ack a;
      if (!v.accepted()) {
        a = MakeAck(c, AckResult::kRejected, v.reason, v.text);
      } else {
        const LoopVerdict lv = sink.Apply(v.command);
        if (!lv.accepted) {
          a = MakeAck(c, AckResult::kRejected, lv.reason, std::string(lv.text));
        } else {
          AckResult r = v.result;
          std::string text = v.text;
          if (lv.clamped) {
            r = AckResult::kAcceptedClamped;
            text += "; the law clamped it further";
          }
          a = MakeAck(c, r, v.reason, text);
          if (c.kind == CommandKind::kSetParams) {
            accepted_params = v.command.params;
            accepted_version = v.command.params_version;
            PublishParams(accepted_params, accepted_version.load(), c.request_id,
                          lv.t_us != 0 ? lv.t_us : MonotonicUs());
          }
          if (c.kind == CommandKind::kSetLoa) {
            a.loa_target = lv.clamped ? lv.loa_target : v.command.loa_target;
            a.loa_rate_per_s = lv.clamped ? lv.loa_rate_per_s : v.command.loa_rate_per_s;
          }
        }
      }
      a.params_version = accepted_version;
      SendAck(a);
      Remember(DedupeKey(c), true, a);
      Count(a);
    }
  }

  // --- tx: telemetry, status, parameters ---------------------------------------------

  // The tx thread's, or PublishTelemetry's caller's (one producer: batch is theirs).
  std::uint64_t batch = 0;
  void WriteTelemetry(const TelemetrySample& s, exotune_msgs_Telemetry* tm) {
    detail::ToMsg(opt.device_id, s, tm);
    dds_write(w_tel.get(), tm);
    auto& tr = detail::StageTrace::Get();
    if (tr.on()) tr.Note("written", s.seq, MonotonicUs());
    if (opt.telemetry_batch > 1 && ++batch % static_cast<std::uint64_t>(opt.telemetry_batch) == 0)
      dds_write_flush(w_tel.get());
    std::lock_guard lock(mu);
    ++stats.telemetry_published;
  }

  void TxLoop() {
    PublishParams(opt.initial_params, opt.initial_params_version, 0, MonotonicUs());
    DeviceStatus loop_status;  // latest from the loop
    DeviceStatus published;
    bool have_published = false;
    std::uint64_t seq = 0, last_pub_us = 0;
    exotune_msgs_Telemetry tm{};
    while (!stop.load()) {
      const std::uint32_t seen_value = wake.value();
      TelemetrySample s;
      bool any = false;
      while (tel_queue.TryPop(&s)) {
        auto& tr = detail::StageTrace::Get();
        if (tr.on()) tr.Note("txpop", s.seq, MonotonicUs());
        WriteTelemetry(s, &tm);
        any = true;
      }
      if (status_box.Load(&loop_status)) {
        std::lock_guard lock(mu);
        last_status = loop_status;
      }
      const std::uint64_t now = MonotonicUs();
      DeviceStatus st = loop_status;
      {
        std::lock_guard lock(mu);
        st.console_present = console_present;
        st.controlling_console.Set(controlling_console);
        st.telemetry_dropped = tel_queue.dropped();
        stats.telemetry_dropped = st.telemetry_dropped;
        st.commands_accepted = stats.commands_accepted;
        st.commands_rejected = stats.commands_rejected;
        st.last_request_id = last_request_id;
      }
      st.schema_hash = controller::kSchemaHash;
      const bool changed = !have_published || st.state != published.state ||
                           st.fault != published.fault || st.loa_target != published.loa_target ||
                           st.params_version != published.params_version ||
                           st.console_present != published.console_present ||
                           st.ramp_frozen != published.ramp_frozen ||
                           st.participant_code.view() != published.participant_code.view();
      const bool due =
          now - last_pub_us >= static_cast<std::uint64_t>(opt.status_period.count()) * 1000u;
      if (changed || due || status_dirty.exchange(false)) {
        st.seq = ++seq;
        if (st.t_sample_us == 0) st.t_sample_us = now;
        exotune_msgs_Status m{};
        detail::ToMsg(opt.device_id, st, &m);
        Write(w_status.get(), &m);
        published = st;
        have_published = true;
        last_pub_us = now;
        std::lock_guard lock(mu);
        ++stats.status_published;
      }
      if (!any) wake.WaitFor(seen_value, std::chrono::milliseconds(20));
    }
  }
};

LinkServer::LinkServer(const ServerOptions& options, CommandSink& sink)
    : impl_(std::make_unique<Impl>(options, sink)) {
  Impl& m = *impl_;
  if (options.device_id.empty() || options.device_id.size() > kDeviceIdMax)
    throw std::runtime_error("device id must be 1-32 characters");
  if (!controller::ValidateSet(options.initial_params).ok())
    throw std::runtime_error("initial parameter set is invalid");
  m.participant = detail::CreateParticipant(options.link, "exotune-device");
  const dds_entity_t pp = m.participant.get();
  m.t_tel = detail::CreateTopic(pp, TopicRole::kTelemetry);
  m.t_status = detail::CreateTopic(pp, TopicRole::kStatus);
  m.t_params = detail::CreateTopic(pp, TopicRole::kParams);
  m.t_cmd = detail::CreateTopic(pp, TopicRole::kCommand);
  m.t_ack = detail::CreateTopic(pp, TopicRole::kAck);
  m.w_tel = detail::CreateWriter(pp, m.t_tel.get(), TopicRole::kTelemetry, options.link);
  m.w_status = detail::CreateWriter(pp, m.t_status.get(), TopicRole::kStatus, options.link);
  m.w_params = detail::CreateWriter(pp, m.t_params.get(), TopicRole::kParams, options.link);
  m.w_ack = detail::CreateWriter(pp, m.t_ack.get(), TopicRole::kAck, options.link);
  m.listener = dds_create_listener(&m);
  dds_lset_liveliness_changed(m.listener, &Impl::OnLiveliness);
  m.r_cmd = detail::CreateReader(pp, m.t_cmd.get(), TopicRole::kCommand, options.link, m.listener);
  if (options.telemetry_batch > 1) dds_write_set_batch(true);

  m.ws = Entity(detail::Check(dds_create_waitset(pp), "dds_create_waitset"));
  m.guard = Entity(detail::Check(dds_create_guardcondition(pp), "dds_create_guardcondition"));
  m.read_cond = Entity(detail::Check(dds_create_readcondition(m.r_cmd.get(), DDS_ANY_STATE),
                                     "dds_create_readcondition"));
  detail::Check(dds_waitset_attach(m.ws.get(), m.read_cond.get(), 1), "dds_waitset_attach");
  detail::Check(dds_waitset_attach(m.ws.get(), m.guard.get(), 2), "dds_waitset_attach");

  m.tx = std::thread([&m] { m.TxLoop(); });
  m.cmd = std::thread([&m] { m.CmdLoop(); });
  m.rx = std::thread([&m] { m.RxLoop(); });
}

LinkServer::~LinkServer() {
  Impl& m = *impl_;
  m.stop.store(true);
  dds_set_guardcondition(m.guard.get(), true);
  m.q_cv.notify_all();
  m.wake.Notify();
  if (m.rx.joinable()) m.rx.join();
  if (m.cmd.joinable()) m.cmd.join();
  if (m.tx.joinable()) m.tx.join();
  m.participant.Reset();  // deletes every child entity; consoles see NO_WRITERS
  if (m.listener != nullptr) dds_delete_listener(m.listener);
}

bool LinkServer::PushTelemetry(const TelemetrySample& s) noexcept {
  auto& tr = detail::StageTrace::Get();
  if (tr.on()) {
    tr.Note("tick", s.seq, s.t_sample_us);
    tr.Note("push", s.seq, MonotonicUs());
  }
  const bool ok = impl_->tel_queue.TryPush(s);
  impl_->wake.Notify();
  return ok;
}

void LinkServer::UpdateStatus(const DeviceStatus& s) noexcept {
  impl_->status_box.Store(s);
  // The tx thread publishes a change at once; with PublishTelemetry nothing else wakes it.
  impl_->wake.Notify();
}

void LinkServer::PublishTelemetry(const TelemetrySample& s) noexcept {
  auto& tr = detail::StageTrace::Get();
  if (tr.on()) {
    tr.Note("tick", s.seq, s.t_sample_us);
    tr.Note("push", s.seq, MonotonicUs());
  }
  exotune_msgs_Telemetry tm{};
  impl_->WriteTelemetry(s, &tm);
}

LinkServer::Stats LinkServer::stats() const {
  std::lock_guard lock(impl_->mu);
  Stats s = impl_->stats;
  s.telemetry_dropped = impl_->tel_queue.dropped();
  return s;
}

const std::string& LinkServer::device_id() const { return impl_->opt.device_id; }

}  // namespace exotune::link
