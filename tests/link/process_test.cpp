// The link between separate processes on loopback, secured: the device is the daemon,
// `exotune-controller --sim` (link_test_util.hpp DeviceArgs), the console is a LinkClient
// in this process or exotune_link_test_client. Each test has its own DDS domain
// (STACK.md: ctest -j tests would otherwise see each other).
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <exotune/link/client.hpp>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <thread>

#include "link_test_util.hpp"

namespace exotune::link::test {
namespace {

using controller::ParamId;
using controller::ParamSet;

constexpr auto kDiscover = ms(10000);  // discovery + security handshake, generous for CI
// A command's answer: 1 s is the console's wait, but a loaded CI machine (an ASan build,
// the other test beside it) has been seen to answer later. Latency is the bench's.
constexpr auto kAck = ms(5000);

std::unique_ptr<Proc> StartDevice(int domain, const std::string& id,
                                  std::vector<std::string> extra = {}) {
  auto p = std::make_unique<Proc>(DeviceArgs(domain, id, std::move(extra)));
  EXPECT_EQ(WaitReady(*p), "ready") << p->Stderr();
  return p;
}

std::unique_ptr<LinkClient> Console(int domain, ClientRole role = ClientRole::kConsole,
                                    const std::string& identity = "console") {
  ClientOptions o;
  o.link = Secured(domain, identity);
  o.role = role;
  o.command_timeout = kAck;
  return std::make_unique<LinkClient>(o);
}

bool Alive(LinkClient& c, const std::string& id, ms timeout = kDiscover) {
  return c.WaitFor(
      id, [](const DeviceInfo& d) { return d.alive && d.have_params; }, timeout);
}

DeviceStatus StatusOf(LinkClient& c, const std::string& id) {
  auto d = c.Device(id);
  return d ? d->status : DeviceStatus{};
}

// The ring appears with the first telemetry sample; under load (ctest -j with the qemu
// and fuzz tests) the secured telemetry reader can match a little later than the command
// topics, so wait for it rather than assume it.
const TelemetryRing* WaitTelemetry(LinkClient& c, const std::string& id, ms timeout) {
  const TelemetryRing* ring = nullptr;
  for (const auto t_end = Clock::now() + timeout; !ring && Clock::now() < t_end;) {
    ring = c.Telemetry(id);
    if (!ring) std::this_thread::sleep_for(ms(10));
  }
  return ring;
}

// The JSON lines of a file (what there is so far).
std::vector<nlohmann::json> JsonLines(const std::string& path) {
  std::vector<nlohmann::json> v;
  std::ifstream f(path);
  for (std::string l; std::getline(f, l);)
    if (!l.empty()) v.push_back(nlohmann::json::parse(l));
  return v;
}

TEST(Discovery, ListsEveryDeviceWithStateAndParticipant) {
  constexpr int kDomain = 61;
  auto a = StartDevice(kDomain, "exo-a");
  auto b = StartDevice(kDomain, "exo-b");
  auto console = Console(kDomain);
  ASSERT_TRUE(Alive(*console, "exo-a"));
  ASSERT_TRUE(Alive(*console, "exo-b"));
  const Outcome o = console->SetParticipant("exo-a", "P-012", 81.5);
  ASSERT_TRUE(o.accepted()) << o.detail << o.ack.text;
  ASSERT_TRUE(console->WaitFor(
      "exo-a", [](const DeviceInfo& d) { return d.status.participant_code.view() == "P-012"; },
      ms(2000)));
  const auto devices = console->Devices();
  ASSERT_EQ(devices.size(), 2u);
  EXPECT_EQ(devices[0].device_id, "exo-a");
  EXPECT_EQ(devices[0].status.state, DeviceState::kIdle);
  EXPECT_DOUBLE_EQ(devices[0].status.body_mass_kg, 81.5);
  EXPECT_EQ(devices[1].device_id, "exo-b");
  // Only the addressed device: the other keeps what the daemon started with.
  EXPECT_EQ(devices[1].status.participant_code.view(), "unset");
  EXPECT_DOUBLE_EQ(devices[1].status.body_mass_kg, 70.0);
}

TEST(Commands, StartRampStopAreAckedAndReachTheLoop) {
  constexpr int kDomain = 62;
  auto dev = StartDevice(kDomain, "exo");
  auto console = Console(kDomain);
  ASSERT_TRUE(Alive(*console, "exo"));
  const Outcome start = console->Start("exo");
  ASSERT_TRUE(start.accepted()) << start.detail;
  EXPECT_EQ(start.ack.result, AckResult::kAccepted);
  const Outcome loa = console->SetLoa("exo", 0.3, 0.1);
  ASSERT_TRUE(loa.accepted()) << loa.ack.text;
  EXPECT_DOUBLE_EQ(loa.ack.loa_target, 0.3);
  ASSERT_TRUE(console->WaitFor(
      "exo",
      [](const DeviceInfo& d) {
        return d.status.state == DeviceState::kAssisting && d.status.loa_target == 0.3 &&
               d.status.loa > 0.0;
      },
      ms(2000)));
  EXPECT_TRUE(StatusOf(*console, "exo").console_present);
  ASSERT_TRUE(console->Stop("exo").accepted());
  EXPECT_TRUE(console->WaitFor(
      "exo", [](const DeviceInfo& d) { return d.status.state == DeviceState::kIdle; }, ms(2000)));
  const TelemetryRing* ring = WaitTelemetry(*console, "exo", ms(3000));
  ASSERT_NE(ring, nullptr) << "no telemetry at all within 3 s";
  const auto until = Clock::now() + ms(2000);
  while (ring->stats().received < 250 && Clock::now() < until) std::this_thread::sleep_for(ms(10));
  EXPECT_GE(ring->stats().received, 250u);  // one second at 250 Hz
  std::vector<TelemetrySample> last;
  EXPECT_EQ(ring->CopyLatest(100, &last), 100u);
  EXPECT_EQ(last.back().seq - last.front().seq, 99u);
}

// The device's ceiling on the level of assistance (--loa-max): a target above it is
// clamped, and the ack says so and to what.
TEST(Commands, LoaAboveTheDeviceCeilingIsClampedAndTheAckSaysSo) {
  constexpr int kDomain = 72;
  auto dev = StartDevice(kDomain, "exo", {"--loa-max", "0.5"});
  auto console = Console(kDomain);
  ASSERT_TRUE(Alive(*console, "exo"));
  const Outcome o = console->SetLoa("exo", 0.8, 0.1);
  ASSERT_EQ(o.status, Outcome::Status::kAcked) << o.detail;
  EXPECT_EQ(o.ack.result, AckResult::kAcceptedClamped) << o.ack.text;
  EXPECT_DOUBLE_EQ(o.ack.loa_target, 0.5);
  ASSERT_TRUE(console->Start("exo").accepted());
  EXPECT_TRUE(console->WaitFor(
      "exo",
      [](const DeviceInfo& d) {
        return d.status.state == DeviceState::kAssisting && d.status.loa_target == 0.5;
      },
      ms(2000)));
}

// The e-stop's zero-torque frame on the daemon's (simulated) CAN bus, as --estop-log
// records it: one line per e-stop, after the console sent it and within a few ticks, and
// sent by the very tick that took the e-stop (the tick telemetry flags, which sent 0 N·m):
// the frame's time lies between that tick's start and the next one's.
TEST(Commands, EstopZeroTorqueFrameIsLoggedFromTheTickThatTookIt) {
  constexpr int kDomain = 71;
  char dir[] = "/tmp/exotune-estop-XXXXXX";
  ASSERT_NE(mkdtemp(dir), nullptr);
  const std::string log = std::string(dir) + "/estop.jsonl";
  auto dev = StartDevice(kDomain, "exo", {"--estop-log", log});
  auto console = Console(kDomain);
  ASSERT_TRUE(Alive(*console, "exo"));
  const TelemetryRing* ring = WaitTelemetry(*console, "exo", ms(3000));
  ASSERT_NE(ring, nullptr) << "no telemetry at all within 3 s";
  for (unsigned n = 1; n <= 2; ++n) {
    SCOPED_TRACE("e-stop " + std::to_string(n));
    if (n > 1) {
      ASSERT_TRUE(console->ClearFault("exo").accepted());
      // As a console does: start once the status says the fault is gone (the link
      // judges a start against the state the device last published, every 10 ms).
      ASSERT_TRUE(console->WaitFor(
          "exo", [](const DeviceInfo& d) { return d.status.state == DeviceState::kIdle; },
          ms(2000)));
    }
    const Outcome start = console->Start("exo");
    ASSERT_TRUE(start.accepted()) << ToString(start.ack.reason) << ": " << start.ack.text;
    ASSERT_TRUE(console->SetLoa("exo", 0.5, 0.1).accepted());
    ASSERT_TRUE(console->WaitFor(
        "exo",
        [](const DeviceInfo& d) {
          return d.status.state == DeviceState::kAssisting && d.status.loa > 0.01;
        },
        ms(3000)));
    const Outcome estop = console->Estop("exo");
    ASSERT_TRUE(estop.accepted()) << estop.detail;
    std::vector<nlohmann::json> lines;
    for (const auto until = Clock::now() + ms(3000);
         (lines = JsonLines(log)).size() < n && Clock::now() < until;)
      std::this_thread::sleep_for(ms(5));
    ASSERT_EQ(lines.size(), n) << dev->Stderr();
    const nlohmann::json& e = lines.back();
    EXPECT_EQ(e["event"], "estop_zero_torque_frame");
    EXPECT_EQ(e["estop"].get<unsigned>(), n);
    const int motor = e["motor"].get<int>();
    EXPECT_TRUE(motor == 1 || motor == 2) << motor;
    const auto t_frame = e["t_us"].get<std::uint64_t>();
    ASSERT_GT(t_frame, estop.ack.t_sent_us);
    const double latency_ms = static_cast<double>(t_frame - estop.ack.t_sent_us) / 1000.0;
    RecordProperty("estop_ms_" + std::to_string(n), std::to_string(latency_ms));
    EXPECT_LT(latency_ms, 100.0);  // the goal is 10 ms (tests/bench/link_bench.sh); CI is loaded
    // The tick that took it: flagged in telemetry; the next tick started after the frame.
    std::vector<TelemetrySample> t;
    for (const auto until = Clock::now() + ms(2000); Clock::now() < until;) {
      ring->CopyLatest(ring->capacity(), &t);
      if (!t.empty() && t.back().t_sample_us > t_frame + 8000) break;
      std::this_thread::sleep_for(ms(10));
    }
    std::size_t k = 0;
    while (k + 1 < t.size() && !(t[k].t_sample_us <= t_frame && t_frame < t[k + 1].t_sample_us))
      ++k;
    ASSERT_LT(k + 1, t.size()) << "no tick around the frame in telemetry";
    EXPECT_EQ(t[k + 1].seq, t[k].seq + 1);
    EXPECT_NE(t[k].flags & kFlagEstop, 0u) << "the frame is not from the e-stop's tick";
    EXPECT_EQ(t[k].side[0].tau_cmd_Nm, 0.0f);
    EXPECT_EQ(t[k].side[1].tau_cmd_Nm, 0.0f);
    ASSERT_GT(k, 0u);
    EXPECT_NE(t[k - 1].flags & kFlagAssisting, 0u) << "assisting up to the e-stop";
  }
  std::error_code ec;
  std::filesystem::remove_all(dir, ec);
}

TEST(Commands, ParameterSetIsAppliedWholeWithANewVersion) {
  constexpr int kDomain = 63;
  auto dev = StartDevice(kDomain, "exo");
  auto console = Console(kDomain);
  ASSERT_TRUE(Alive(*console, "exo"));
  const auto before = console->Device("exo")->params;
  EXPECT_EQ(before.version, 1u);
  EXPECT_EQ(before.values.size(), controller::kParamCount);
  ParamSet p = ParamSet::Defaults();
  p[ParamId::kGaitKExtLeft] = 2.25;
  p[ParamId::kGaitKExtRight] = 2.5;
  const Outcome o = console->SetParams("exo", p, before.version);
  ASSERT_TRUE(o.accepted()) << o.ack.text;
  EXPECT_EQ(o.ack.params_version, 2u);
  ASSERT_TRUE(console->WaitFor(
      "exo",
      [](const DeviceInfo& d) { return d.params.version == 2 && d.status.params_version == 2; },
      ms(2000)));
  const auto after = console->Device("exo")->params;
  EXPECT_EQ(after.values[static_cast<std::size_t>(ParamId::kGaitKExtLeft)].value, 2.25);
  EXPECT_EQ(after.values[static_cast<std::size_t>(ParamId::kGaitKExtRight)].value, 2.5);
  EXPECT_EQ(after.request_id, o.ack.request_id);
}

TEST(Commands, SetBasedOnAStaleVersionIsRejected) {
  constexpr int kDomain = 64;
  auto dev = StartDevice(kDomain, "exo");
  auto console = Console(kDomain);
  ASSERT_TRUE(Alive(*console, "exo"));
  ParamSet p = ParamSet::Defaults();
  p[ParamId::kGaitKFlexLeft] = 2.0;
  ASSERT_TRUE(console->SetParams("exo", p, 1).accepted());
  p[ParamId::kGaitKFlexLeft] = 3.0;  // a second console that still saw version 1
  const Outcome o = console->SetParams("exo", p, 1);
  ASSERT_EQ(o.status, Outcome::Status::kAcked);
  EXPECT_EQ(o.ack.reason, Reason::kStaleVersion);
  EXPECT_EQ(o.ack.params_version, 2u);
}

TEST(Commands, RetriedRequestIsAnsweredAgainButAppliedOnce) {
  constexpr int kDomain = 65;
  auto dev = StartDevice(kDomain, "exo");
  auto console = Console(kDomain);
  ASSERT_TRUE(Alive(*console, "exo"));
  Command c;
  c.device_id = "exo";
  c.kind = CommandKind::kSetParams;
  ParamSet p = ParamSet::Defaults();
  p[ParamId::kStsKLeft] = 1.0;
  c.values = ToNamedValues(p);
  c.based_on_version = 1;
  c.schema_hash = controller::kSchemaHash;
  c.request_id = console->NextRequestId();
  const Outcome first = console->SendAndWait(c, kAck);
  ASSERT_TRUE(first.accepted());
  EXPECT_FALSE(first.ack.duplicate);
  for (int i = 0; i < 3; ++i) {
    Outcome retry = console->SendAndWait(c, kAck);  // same request id
    // A retry whose answer is late (CI saw one on a loaded VM) is what retries are for:
    // send the same request again; it still must not be applied twice (checked below).
    for (int again = 0; again < 2 && retry.status == Outcome::Status::kTimeout; ++again)
      retry = console->SendAndWait(c, kAck);
    ASSERT_EQ(retry.status, Outcome::Status::kAcked);
    EXPECT_TRUE(retry.ack.duplicate);
    EXPECT_TRUE(retry.ack.accepted());
    EXPECT_EQ(retry.ack.params_version, 2u);
  }
  std::this_thread::sleep_for(ms(300));
  EXPECT_EQ(console->Device("exo")->params.version, 2u);
  EXPECT_EQ(StatusOf(*console, "exo").commands_accepted, 1u);
}

struct BadCase {
  const char* name;
  Command command;
  Reason reason;
};

TEST(BadInput, EachIsRejectedWithItsReasonAndNothingChanges) {
  constexpr int kDomain = 66;
  // Many commands in a row: lift the flood limit (tested on its own below).
  auto dev = StartDevice(kDomain, "exo", {"--command-rate-limit", "1000"});
  auto console = Console(kDomain);
  ASSERT_TRUE(Alive(*console, "exo"));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  auto params = [](auto&& edit) {
    Command c;
    c.device_id = "exo";
    c.kind = CommandKind::kSetParams;
    c.values = ToNamedValues(ParamSet::Defaults());
    c.based_on_version = 1;
    c.schema_hash = controller::kSchemaHash;
    edit(c);
    return c;
  };
  auto loa = [](double t, double r) {
    Command c;
    c.device_id = "exo";
    c.kind = CommandKind::kSetLoa;
    c.loa_target = t;
    c.loa_rate_per_s = r;
    return c;
  };
  auto person = [](const char* code, double kg) {
    Command c;
    c.device_id = "exo";
    c.kind = CommandKind::kSetParticipant;
    c.participant_code = code;
    c.body_mass_kg = kg;
    return c;
  };
  Command unknown_kind;
  unknown_kind.device_id = "exo";
  unknown_kind.kind = static_cast<CommandKind>(99);
  const std::vector<BadCase> cases = {
      {"nan", params([&](Command& c) { c.values[0].value = nan; }), Reason::kNonFinite},
      {"inf", params([](Command& c) { c.values[3].value = INFINITY; }), Reason::kNonFinite},
      {"above max", params([](Command& c) { c.values[0].value = 99; }), Reason::kOutOfRange},
      {"below min", params([](Command& c) { c.values[0].value = -1; }), Reason::kOutOfRange},
      {"unknown name", params([](Command& c) { c.values[5].name = "gait.k_nope"; }),
       Reason::kUnknownParam},
      {"missing", params([](Command& c) { c.values.pop_back(); }), Reason::kMissingParam},
      {"duplicate", params([](Command& c) { c.values.push_back(c.values[1]); }),
       Reason::kDuplicateParam},
      {"schema", params([](Command& c) { c.schema_hash = 12345; }), Reason::kSchemaMismatch},
      {"stale", params([](Command& c) { c.based_on_version = 0; }), Reason::kStaleVersion},
      {"loa 5", loa(5.0, 0.1), Reason::kAbsurdLoaTarget},
      {"loa -1", loa(-1.0, 0.1), Reason::kAbsurdLoaTarget},
      {"loa nan", loa(nan, 0.1), Reason::kNonFinite},
      {"rate 0", loa(0.5, 0.0), Reason::kBadLoaRate},
      {"mass nan", person("P1", nan), Reason::kNonFinite},
      {"mass 5", person("P1", 5.0), Reason::kBadBodyMass},
      {"code", person("no spaces allowed", 70.0), Reason::kBadParticipantCode},
      {"kind", unknown_kind, Reason::kUnknownKind},
  };
  for (const BadCase& bc : cases) {
    const Outcome o = console->SendAndWait(bc.command, kAck);
    ASSERT_EQ(o.status, Outcome::Status::kAcked) << bc.name;
    EXPECT_EQ(o.ack.result, AckResult::kRejected) << bc.name;
    EXPECT_EQ(o.ack.reason, bc.reason) << bc.name << ": " << o.ack.text;
    EXPECT_FALSE(o.ack.text.empty()) << bc.name;
  }
  // While assisting: non-live parameters and the participant are refused.
  ASSERT_TRUE(console->Start("exo").accepted());
  ASSERT_TRUE(console->WaitFor(
      "exo", [](const DeviceInfo& d) { return d.status.state == DeviceState::kAssisting; },
      ms(2000)));
  ParamSet p = ParamSet::Defaults();
  p[ParamId::kOutTorqueCutoff] = 6.0;
  EXPECT_EQ(console->SetParams("exo", p, 1).ack.reason, Reason::kRefusedWhileAssisting);
  EXPECT_EQ(console->SetParticipant("exo", "P2", 70).ack.reason, Reason::kRefusedWhileAssisting);
  // After an e-stop: start is refused until the fault is cleared.
  ASSERT_TRUE(console->Estop("exo").accepted());
  ASSERT_TRUE(console->WaitFor(
      "exo", [](const DeviceInfo& d) { return d.status.state == DeviceState::kFaulted; },
      ms(2000)));
  EXPECT_EQ(console->Start("exo").ack.reason, Reason::kFaultLatched);
  EXPECT_EQ(console->SetLoa("exo", 0.2, 0.1).ack.reason, Reason::kFaultLatched);
  // Nothing of the above changed the parameters.
  std::this_thread::sleep_for(ms(200));
  EXPECT_EQ(console->Device("exo")->params.version, 1u);
  EXPECT_EQ(StatusOf(*console, "exo").params_version, 1u);
}

TEST(BadInput, FloodIsRateLimitedEstopStillPassesAndTheLoopKeepsTime) {
  constexpr int kDomain = 67;
  auto dev = StartDevice(kDomain, "exo");
  auto console = Console(kDomain);
  ASSERT_TRUE(Alive(*console, "exo"));
  const DeviceStatus s0 = StatusOf(*console, "exo");
  const auto t0 = Clock::now();
  std::atomic<int> accepted{0}, limited{0}, after_estop{0}, other{0};
  std::thread flood([&] {
    for (int i = 0; i < 400; ++i) {
      const Outcome o = console->SetLoa("exo", 0.0, 0.1);
      if (o.accepted())
        ++accepted;
      else if (o.status == Outcome::Status::kAcked && o.ack.reason == Reason::kRateLimited)
        ++limited;
      else if (o.status == Outcome::Status::kAcked && o.ack.reason == Reason::kFaultLatched)
        ++after_estop;  // the flood outlived the e-stop (slow builds): rightly refused
      else
        ++other;
    }
  });
  std::this_thread::sleep_for(ms(200));
  const Outcome estop = console->Estop("exo");  // in the middle of the flood
  flood.join();
  const double flood_s = std::chrono::duration<double>(Clock::now() - t0).count();
  ASSERT_TRUE(estop.accepted());
  // Not queued behind the flood (400 commands: seconds of them). Its latency goal (10 ms)
  // is the bench's; a test on a loaded machine only bounds it well below the flood's.
  EXPECT_LT(estop.rtt_ms, 250.0);
  EXPECT_GT(limited.load(), 0);
  EXPECT_EQ(other.load(), 0);
  // Burst 20 plus 20 per second (ServerOptions defaults), with a little slack.
  EXPECT_LE(accepted.load(), 20 + static_cast<int>(20 * flood_s) + 2);
  std::this_thread::sleep_for(ms(300));
  const DeviceStatus s1 = StatusOf(*console, "exo");
  EXPECT_EQ(s1.state, DeviceState::kFaulted);
  const double elapsed_s = static_cast<double>(s1.t_sample_us - s0.t_sample_us) * 1e-6;
  const double ticks = static_cast<double>(s1.ticks - s0.ticks);
  EXPECT_GT(ticks, 0.9 * 250.0 * elapsed_s) << "the loop lost time under the flood";
  // A starved loop loses ticks (above) and overruns on most of them. A loaded 2-core CI VM
  // running ctest -j also preempts a healthy loop past one period now and then (CI saw 3 in
  // ~450 ticks), so the bound is a rate: at most 1 % of the ticks, plus 2.
  EXPECT_LE(static_cast<double>(s1.overruns - s0.overruns), 2.0 + 0.01 * ticks)
      << "the flood made the loop overrun";
}

TEST(LateJoiner, SeesTheStatusAndTheAppliedSetAtOnce) {
  constexpr int kDomain = 68;
  auto dev = StartDevice(kDomain, "exo");
  {
    auto first = Console(kDomain);
    ASSERT_TRUE(Alive(*first, "exo"));
    ParamSet p = ParamSet::Defaults();
    p[ParamId::kDescentLambda] = 0.5;
    ASSERT_TRUE(first->SetParams("exo", p, 1).accepted());
    ASSERT_TRUE(first->Start("exo").accepted());
  }
  auto late = Console(kDomain);
  ASSERT_TRUE(Alive(*late, "exo"));
  const DeviceInfo d = *late->Device("exo");
  EXPECT_EQ(d.params.version, 2u);
  EXPECT_EQ(d.params.values[static_cast<std::size_t>(ParamId::kDescentLambda)].value, 0.5);
  EXPECT_EQ(d.status.state, DeviceState::kAssisting);
}

// One console controls the device at a time: the one whose command was last accepted,
// while it is there. Another console is refused (controlled_elsewhere, naming the
// controller) except for stop and e-stop, which anyone at the bench may send and which do
// not take control; once the controlling console is gone, the other's next command takes
// control.
TEST(Control, AnotherConsoleMayOnlyStopUntilTheControllingOneIsGone) {
  constexpr int kDomain = 74;
  auto dev = StartDevice(kDomain, "exo");
  Proc first(ClientArgs(kDomain));
  const std::string ready = first.WaitLine("READY", ms(10000));
  ASSERT_EQ(ready.rfind("READY", 0), 0u) << first.Stderr();
  const std::string first_id = Field(ready, "console_id");
  ASSERT_FALSE(first_id.empty()) << ready;
  ASSERT_EQ(first.Ask("wait-alive exo 10000").rfind("ok", 0), 0u);
  ASSERT_EQ(Field(first.Ask("send exo start timeout=5000"), "result"), "accepted");

  auto second = Console(kDomain);
  ASSERT_TRUE(Alive(*second, "exo"));
  ASSERT_NE(second->console_id(), first_id);
  auto controlled_by = [&](const std::string& id) {
    return second->WaitFor(
        "exo",
        [&](const DeviceInfo& d) {
          return d.status.console_present && d.status.controlling_console.view() == id;
        },
        kDiscover);
  };
  ASSERT_TRUE(controlled_by(first_id));
  const Outcome loa = second->SetLoa("exo", 0.5, 0.1);
  ASSERT_EQ(loa.status, Outcome::Status::kAcked);
  EXPECT_EQ(loa.ack.reason, Reason::kControlledElsewhere) << loa.ack.text;
  EXPECT_NE(loa.ack.text.find(first_id), std::string::npos) << loa.ack.text;
  EXPECT_EQ(second->Start("exo").ack.reason, Reason::kControlledElsewhere);
  ParamSet p = ParamSet::Defaults();
  p[ParamId::kDescentLambda] = 0.5;
  EXPECT_EQ(second->SetParams("exo", p, 1).ack.reason, Reason::kControlledElsewhere);
  EXPECT_EQ(second->SetParticipant("exo", "P-2", 70).ack.reason, Reason::kControlledElsewhere);

  // Its stop and e-stop are taken; control stays with the first console.
  EXPECT_TRUE(second->Stop("exo").accepted());
  EXPECT_EQ(Field(first.Ask("send exo loa target=0.2 rate=0.1 timeout=5000"), "result"),
            "accepted");
  EXPECT_TRUE(second->Estop("exo").accepted());
  ASSERT_TRUE(second->WaitFor(
      "exo", [](const DeviceInfo& d) { return d.status.state == DeviceState::kFaulted; },
      ms(3000)));
  EXPECT_EQ(second->ClearFault("exo").ack.reason, Reason::kControlledElsewhere)
      << "releasing a stop is the controlling console's";
  EXPECT_EQ(Field(first.Ask("send exo clear timeout=5000"), "result"), "accepted");
  ASSERT_TRUE(controlled_by(first_id));
  EXPECT_EQ(StatusOf(*second, "exo").params_version, 1u) << "the refused set was not applied";

  // The first console goes: the second's next command takes control.
  first.Kill(SIGKILL);
  ASSERT_TRUE(second->WaitFor(
      "exo", [](const DeviceInfo& d) { return !d.status.console_present; }, ms(5000)));
  const Outcome taken = second->SetLoa("exo", 0.3, 0.1);
  EXPECT_TRUE(taken.accepted()) << ToString(taken.ack.reason) << ": " << taken.ack.text;
  EXPECT_TRUE(controlled_by(second->console_id()));
}

TEST(Loss, DeviceKilledWithSigkillIsNoticedWithinOneSecond) {
  constexpr int kDomain = 69;
  auto dev = StartDevice(kDomain, "exo");
  auto console = Console(kDomain);
  ASSERT_TRUE(Alive(*console, "exo"));
  std::this_thread::sleep_for(ms(300));
  const auto t0 = Clock::now();
  dev->Kill(SIGKILL);
  ASSERT_TRUE(console->WaitFor(
      "exo", [](const DeviceInfo& d) { return !d.alive; }, ms(3000)));
  const double noticed_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  EXPECT_LT(noticed_ms, 1000.0);
  RecordProperty("noticed_ms", std::to_string(noticed_ms));
  const Outcome o = console->Start("exo");  // the console refuses to pretend
  EXPECT_EQ(o.status, Outcome::Status::kDeviceLost);
  EXPECT_FALSE(console->Device("exo")->lost_reason.empty());
}

TEST(Loss, ConsoleKilledWithSigkillDeviceHoldsAssistanceAndFreezesTheRamp) {
  constexpr int kDomain = 70;
  auto dev = StartDevice(kDomain, "exo");
  auto watcher = Console(kDomain, ClientRole::kObserver, "observer");  // never commands
  Proc console(ClientArgs(kDomain));
  ASSERT_EQ(console.WaitLine("READY", ms(10000)).rfind("READY", 0), 0u) << console.Stderr();
  ASSERT_EQ(console.Ask("wait-alive exo 10000").rfind("ok", 0), 0u);
  ASSERT_EQ(Field(console.Ask("send exo start"), "result"), "accepted");
  // A slow ramp (0.1 /s to 0.8): it is in progress when the console dies.
  ASSERT_EQ(Field(console.Ask("send exo loa target=0.8 rate=0.1"), "result"), "accepted");
  ASSERT_TRUE(watcher->WaitFor(
      "exo", [](const DeviceInfo& d) { return d.alive && d.status.console_present; }, kDiscover));
  std::this_thread::sleep_for(ms(500));
  const auto t0 = Clock::now();
  console.Kill(SIGKILL);
  const std::string lost = dev->WaitLine("CONSOLE_LOST", ms(3000));
  const double noticed_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  ASSERT_FALSE(lost.empty());
  EXPECT_LT(noticed_ms, 1000.0);
  EXPECT_EQ(Field(lost, "state"), "assisting");  // no loss of assistance mid-stride
  ASSERT_TRUE(watcher->WaitFor(
      "exo", [](const DeviceInfo& d) { return !d.status.console_present && d.status.ramp_frozen; },
      ms(1000)));
  const double loa0 = StatusOf(*watcher, "exo").loa;
  std::this_thread::sleep_for(ms(600));
  const DeviceStatus s = StatusOf(*watcher, "exo");
  EXPECT_EQ(s.state, DeviceState::kAssisting);
  EXPECT_GT(s.loa, 0.0);
  EXPECT_DOUBLE_EQ(s.loa, loa0);  // frozen, neither ramping on nor dropping
  EXPECT_LT(s.loa, 0.8);
}

// Issue 4: under --sim the telemetry carries the simulated participant's moments, so the
// console can show the biological moment live. While assisting, each side's normative
// and biological moments are finite, and the biological one is the normative minus the
// torque the simulated motor delivered. That torque comes back in the next tick's motor
// reply (tau_measured_Nm: the reply to a command reports the torque before the motor
// steps on), through the AK80-9 codec's 12-bit torque field (36 N·m / 4095 = 8.8 mN·m a
// step, truncated rather than rounded: measured worst 8.79 mN·m), so the check is to one
// step plus float rounding.
TEST(Telemetry, SimCarriesNormativeAndBiologicalMomentsWithBioNormativeMinusExo) {
  constexpr int kDomain = 73;
  char dir[] = "/tmp/exotune-simtruth-XXXXXX";
  ASSERT_NE(mkdtemp(dir), nullptr);
  const std::string scenario = std::string(dir) + "/walk.scenario";
  std::ofstream(scenario) << "seed 3\nwalk natural 300\n";  // walking from the first tick
  auto dev = StartDevice(kDomain, "exo", {"--scenario", scenario});
  auto console = Console(kDomain);
  ASSERT_TRUE(Alive(*console, "exo"));
  const TelemetryRing* ring = WaitTelemetry(*console, "exo", ms(3000));
  ASSERT_NE(ring, nullptr) << "no telemetry at all within 3 s";
  ASSERT_TRUE(console->Start("exo").accepted());
  ASSERT_TRUE(console->SetLoa("exo", 0.6, 1.0).accepted());
  ASSERT_TRUE(console->WaitFor(
      "exo", [](const DeviceInfo& d) { return d.status.loa > 0.55; }, ms(10000)));
  std::this_thread::sleep_for(ms(2500));  // two strides and more at that level
  std::vector<TelemetrySample> t;
  ring->CopyLatest(500, &t);
  ASSERT_GE(t.size(), 400u);
  constexpr float kTol_Nm = 36.0f / 4095.0f + 0.001f;  // one codec step, float rounding
  std::size_t pairs = 0, off = 0;
  float max_exo_Nm = 0.0f, max_normative_Nm = 0.0f, worst_Nm = 0.0f;
  for (std::size_t k = 0; k + 1 < t.size(); ++k) {
    const TelemetrySample& a = t[k];
    ASSERT_TRUE(a.sim_truth) << "seq " << a.seq;
    for (std::size_t i = 0; i < 2; ++i) {
      ASSERT_TRUE(std::isfinite(a.normative_moment_Nm[i])) << "seq " << a.seq << " side " << i;
      ASSERT_TRUE(std::isfinite(a.bio_moment_Nm[i])) << "seq " << a.seq << " side " << i;
    }
    const TelemetrySample& b = t[k + 1];
    if (b.seq != a.seq + 1 || !(a.flags & kFlagAssisting) || !(b.flags & kFlagAssisting)) continue;
    for (std::size_t i = 0; i < 2; ++i) {
      const float exo = b.side[i].tau_measured_Nm;
      const float err = std::fabs(a.bio_moment_Nm[i] - (a.normative_moment_Nm[i] - exo));
      ++pairs;
      if (err > kTol_Nm) ++off;
      worst_Nm = std::max(worst_Nm, err);
      max_exo_Nm = std::max(max_exo_Nm, std::fabs(exo));
      max_normative_Nm = std::max(max_normative_Nm, std::fabs(a.normative_moment_Nm[i]));
    }
  }
  RecordProperty("bio_check_worst_Nm", std::to_string(worst_Nm));
  ASSERT_GE(pairs, 600u) << "too few consecutive assisting ticks";
  EXPECT_EQ(off, 0u) << off << " of " << pairs << " side-ticks off, worst " << worst_Nm << " N·m";
  // Not 0 = 0 - 0: walking at 70 kg loads the hip by tens of N·m, the exo assists by several.
  EXPECT_GT(max_normative_Nm, 20.0f);
  EXPECT_GT(max_exo_Nm, 3.0f);
  std::error_code ec;
  std::filesystem::remove_all(dir, ec);
}

}  // namespace
}  // namespace exotune::link::test
