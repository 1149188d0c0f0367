// DDS Security between processes: an unauthenticated participant sees nothing, an
// observer reads but can never command, forged permissions and a foreign CA are refused.
#include <gtest/gtest.h>

#include <exotune/link/client.hpp>
#include <thread>

#include "link_test_util.hpp"

namespace exotune::link::test {
namespace {

constexpr auto kDiscover = ms(10000);
constexpr auto kQuiet = ms(4000);  // long enough for discovery + handshake to have happened

std::unique_ptr<Proc> StartDevice(int domain, const std::string& id) {
  auto p = std::make_unique<Proc>(DeviceArgs(domain, id));  // the daemon, --sim
  EXPECT_EQ(WaitReady(*p), "ready") << p->Stderr();
  return p;
}

std::unique_ptr<LinkClient> Client(const LinkOptions& lo, ClientRole role) {
  ClientOptions o;
  o.link = lo;
  o.role = role;
  return std::make_unique<LinkClient>(o);
}

TEST(Security, UnauthenticatedParticipantDiscoversAndReadsNothing) {
  constexpr int kDomain = 80;
  auto dev = StartDevice(kDomain, "exo");
  // Its own process: Cyclone 0.10.2 crashed (measured) when one process held a secured
  // and an unsecured participant on the same domain.
  Proc intruder({EXOTUNE_LINK_CLIENT, "--domain", std::to_string(kDomain), "--no-security"});
  ASSERT_EQ(intruder.WaitLine("READY", ms(10000)).rfind("READY", 0), 0u) << intruder.Stderr();
  std::this_thread::sleep_for(kQuiet);
  EXPECT_EQ(intruder.Ask("devices"), "devices");                   // no device discovered
  EXPECT_EQ(intruder.Ask("telemetry exo 0.1"), "telemetry none");  // no sample read
  EXPECT_EQ(intruder.Ask("send exo estop").rfind("outcome device_lost", 0), 0u);
  // Meanwhile a real console sees the device, and that no command ever arrived.
  auto console = Client(Secured(kDomain, "console"), ClientRole::kConsole);
  ASSERT_TRUE(console->WaitFor(
      "exo", [](const DeviceInfo& d) { return d.alive; }, kDiscover));
  const DeviceStatus s = console->Device("exo")->status;
  EXPECT_EQ(s.commands_accepted + s.commands_rejected, 0u);
}

TEST(Security, ObserverReadsTelemetryAndStatusButCannotCommand) {
  constexpr int kDomain = 81;
  auto dev = StartDevice(kDomain, "exo");
  auto observer = Client(Secured(kDomain, "observer"), ClientRole::kObserver);
  ASSERT_TRUE(observer->WaitFor(
      "exo", [](const DeviceInfo& d) { return d.alive; }, kDiscover));
  // Telemetry comes on its own reader, which under load can match later than the status
  // one: wait for more than 10 samples (40 ms of them) rather than assume them.
  const TelemetryRing* ring = nullptr;
  for (const auto t_end = Clock::now() + kDiscover; Clock::now() < t_end;) {
    ring = observer->Telemetry("exo");
    if (ring && ring->stats().received > 10) break;
    std::this_thread::sleep_for(ms(10));
  }
  ASSERT_NE(ring, nullptr);
  EXPECT_GT(ring->stats().received, 10u);
  EXPECT_FALSE(observer->Device("exo")->have_params);  // not granted
  EXPECT_EQ(observer->Estop("exo").status, Outcome::Status::kNotAllowed);
  // The observer identity cannot even create a command writer: DDS Security refuses it
  // locally (-13), so a modified client could not send one either.
  try {
    Client(Secured(kDomain, "observer"), ClientRole::kConsole);
    FAIL() << "an observer identity created a command writer";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("not allowed"), std::string::npos) << e.what();
  }
  std::this_thread::sleep_for(ms(300));
  const DeviceStatus s = observer->Device("exo")->status;
  EXPECT_EQ(s.commands_accepted + s.commands_rejected, 0u);
  EXPECT_FALSE(s.console_present);
}

TEST(Security, ObserverWithAConsolesPermissionsIsRefused) {
  constexpr int kDomain = 82;
  LinkOptions forged = Secured(kDomain, "observer");
  forged.security->permissions = std::string(EXOTUNE_LINK_PKI) + "/console.permissions.p7s";
  EXPECT_THROW(Client(forged, ClientRole::kConsole), std::runtime_error);
}

TEST(Security, ConsoleFromAForeignCaIsRefused) {
  constexpr int kDomain = 83;
  auto dev = StartDevice(kDomain, "exo");
  const std::string foreign_dir = std::string(EXOTUNE_LINK_PKI) + "/foreign";
  // A self-consistent PKI of another clinic: it starts, but no handshake succeeds. Its own
  // process (Cyclone 0.10.2 mixes up participants of different CAs in one process).
  Proc foreign({EXOTUNE_LINK_CLIENT, "--domain", std::to_string(kDomain), "--pki", foreign_dir});
  ASSERT_EQ(foreign.WaitLine("READY", ms(10000)).rfind("READY", 0), 0u) << foreign.Stderr();
  // Its certificate presented against our CA is refused at once.
  Proc mixed({EXOTUNE_LINK_CLIENT, "--domain", std::to_string(kDomain), "--pki", EXOTUNE_LINK_PKI,
              "--cert", foreign_dir + "/console.cert.pem", "--key",
              foreign_dir + "/console.key.pem"});
  EXPECT_EQ(mixed.ReadLine(ms(10000)).rfind("ERROR", 0), 0u);
  EXPECT_EQ(mixed.Wait(ms(5000)), 3);
  std::this_thread::sleep_for(kQuiet);
  EXPECT_EQ(foreign.Ask("devices"), "devices");
  EXPECT_EQ(foreign.Ask("send exo estop").rfind("outcome device_lost", 0), 0u);
  // The device saw no command.
  auto observer = Client(Secured(kDomain, "observer"), ClientRole::kObserver);
  ASSERT_TRUE(observer->WaitFor(
      "exo", [](const DeviceInfo& d) { return d.alive; }, kDiscover));
  const DeviceStatus s = observer->Device("exo")->status;
  EXPECT_EQ(s.commands_accepted + s.commands_rejected, 0u);
  EXPECT_NE(s.state, DeviceState::kFaulted);  // the foreign e-stop never arrived
}

}  // namespace
}  // namespace exotune::link::test
