// The link across two network namespaces joined by a veth pair that the test creates:
// the device (the daemon, `exotune-controller --sim`) in one, the console
// (exotune_link_test_client) in the other. Cutting the
// veth is a cut network: the device holds assistance and freezes the ramp, the console
// marks the device lost within 1 s and refuses commands; after the link returns the
// console resynchronises from transient-local state and control resumes.
//
// Needs root, ip(8) and veth. Without them main() exits 77, which ctest reports as
// SKIPPED (SKIP_RETURN_CODE), never as passed.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <string>
#include <thread>

#include "link_test_util.hpp"

namespace exotune::link::test {
namespace {

int Sh(const std::string& cmd) {
  const int rc = std::system((cmd + " >/dev/null 2>&1").c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

// Two namespaces and a veth pair, named after this process so parallel runs differ.
class Netns {
 public:
  Netns() : a_("xtl" + std::to_string(getpid()) + "a"), b_("xtl" + std::to_string(getpid()) + "b") {
    const std::string va = "v" + a_, vb = "v" + b_;
    const int o = getpid() % 200 + 20;
    const std::string net = "10.213." + std::to_string(o) + ".";
    ok_ = Sh("ip netns add " + a_) == 0 && Sh("ip netns add " + b_) == 0 &&
          Sh("ip link add " + va + " type veth peer name " + vb) == 0 &&
          Sh("ip link set " + va + " netns " + a_) == 0 &&
          Sh("ip link set " + vb + " netns " + b_) == 0 &&
          Sh("ip -n " + a_ + " addr add " + net + "1/24 dev " + va) == 0 &&
          Sh("ip -n " + b_ + " addr add " + net + "2/24 dev " + vb) == 0 &&
          Sh("ip -n " + a_ + " link set lo up") == 0 &&
          Sh("ip -n " + b_ + " link set lo up") == 0 &&
          Sh("ip -n " + a_ + " link set " + va + " up") == 0 &&
          Sh("ip -n " + b_ + " link set " + vb + " up") == 0;
  }
  ~Netns() {
    Sh("ip netns del " + a_);  // deleting a namespace deletes its end of the veth pair
    Sh("ip netns del " + b_);
  }
  bool ok() const { return ok_; }
  std::vector<std::string> InA() const { return {"ip", "netns", "exec", a_}; }
  std::vector<std::string> InB() const { return {"ip", "netns", "exec", b_}; }
  bool SetDeviceSide(bool up) const {
    return Sh("ip -n " + a_ + " link set v" + a_ + (up ? " up" : " down")) == 0;
  }

 private:
  std::string a_, b_;
  bool ok_ = false;
};

double Ms(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

TEST(Netns, CutLinkDeviceHoldsConsoleResyncs) {
  constexpr int kDomain = 140;
  Netns ns;
  ASSERT_TRUE(ns.ok());
  Proc dev(DeviceArgs(kDomain, "exo", {}, ns.InA()));
  ASSERT_EQ(WaitReady(dev), "ready") << dev.Stderr();
  Proc console(ClientArgs(kDomain, {}, ns.InB()));
  ASSERT_EQ(console.WaitLine("READY", ms(10000)).rfind("READY", 0), 0u) << console.Stderr();
  ASSERT_EQ(console.Ask("wait-alive exo 15000").rfind("ok", 0), 0u) << dev.Stderr();
  ASSERT_EQ(Field(console.Ask("send exo start timeout=5000"), "result"), "accepted");
  ASSERT_EQ(Field(console.Ask("send exo loa target=0.8 rate=0.1 timeout=5000"), "result"),
            "accepted");
  ASSERT_EQ(console.Ask("sleep 600"), "ok");

  // Cut.
  const auto t0 = Clock::now();
  ASSERT_TRUE(ns.SetDeviceSide(false));
  const std::string lost = console.Ask("wait-lost exo 3000");
  EXPECT_EQ(lost.rfind("ok", 0), 0u) << lost;
  EXPECT_LT(std::stod(Field(lost, "waited_ms")), 1000.0) << lost;
  // The console refuses to pretend: no command goes to a lost device.
  EXPECT_EQ(console.Ask("send exo loa target=0.1 rate=0.1").rfind("outcome device_lost", 0), 0u);
  // The device noticed too, and holds.
  const std::string held = dev.WaitLine("CONSOLE_LOST", ms(3000));
  ASSERT_FALSE(held.empty()) << dev.Stderr();
  EXPECT_LT(Ms(t0), 1500.0);
  EXPECT_EQ(Field(held, "state"), "assisting");
  std::this_thread::sleep_for(ms(2000));  // a cut longer than every lease

  // Restore: the console resynchronises from transient-local state.
  ASSERT_TRUE(ns.SetDeviceSide(true));
  const std::string back = console.Ask("wait-alive exo 20000", ms(25000));
  ASSERT_EQ(back.rfind("ok", 0), 0u) << back;
  const std::string status = console.Ask("status exo");
  EXPECT_EQ(Field(status, "state"), "assisting") << status;
  EXPECT_EQ(Field(status, "params_version"), "1") << status;
  // The level held during the cut: frozen at the value it had when the console went.
  const double loa_at_loss = std::stod(Field(held, "loa"));
  EXPECT_GT(loa_at_loss, 0.0);
  const std::string resumed = dev.WaitLine("CONSOLE_BACK", ms(15000));
  ASSERT_FALSE(resumed.empty()) << "the device did not see its console come back";
  EXPECT_NEAR(std::stod(Field(resumed, "loa")), loa_at_loss, 1e-9) << resumed;
  // And every status in between (the daemon looks every 10 ms) had that level.
  EXPECT_NEAR(std::stod(Field(resumed, "held_min")), loa_at_loss, 1e-9) << resumed;
  EXPECT_NEAR(std::stod(Field(resumed, "held_max")), loa_at_loss, 1e-9) << resumed;
  // Control resumes; nothing sent before the cut is applied again.
  // (5 s for the answer: the command and ack readers match again after the cut, and a
  // loaded machine is slow at it.)
  const std::string ack = console.Ask("send exo loa target=0.2 rate=0.1 timeout=5000");
  EXPECT_EQ(Field(ack, "result"), "accepted") << ack;
  EXPECT_EQ(Field(ack, "dup"), "0");
  EXPECT_EQ(console.Ask("late-acks"), "late n=0");
  ASSERT_EQ(console.Ask("sleep 300"), "ok");  // the next status carries the counters
  const std::string after = console.Ask("status exo");
  EXPECT_EQ(Field(after, "accepted"), "3") << after;  // start, loa, loa: each once
}

TEST(Netns, Kill9DeviceAcrossVethNoticedWithin1s) {
  constexpr int kDomain = 141;
  Netns ns;
  ASSERT_TRUE(ns.ok());
  Proc dev(DeviceArgs(kDomain, "exo", {}, ns.InA()));
  ASSERT_EQ(WaitReady(dev), "ready") << dev.Stderr();
  Proc console(ClientArgs(kDomain, {}, ns.InB()));
  ASSERT_EQ(console.WaitLine("READY", ms(10000)).rfind("READY", 0), 0u) << console.Stderr();
  ASSERT_EQ(console.Ask("wait-alive exo 15000").rfind("ok", 0), 0u);
  ASSERT_EQ(console.Ask("sleep 300"), "ok");
  dev.Kill(SIGKILL);  // `ip netns exec` execs: the pid is the device's
  const std::string lost = console.Ask("wait-lost exo 3000");
  ASSERT_EQ(lost.rfind("ok", 0), 0u) << lost;
  EXPECT_LT(std::stod(Field(lost, "waited_ms")), 1000.0) << lost;
  EXPECT_EQ(console.Ask("send exo start").rfind("outcome device_lost", 0), 0u);
}

}  // namespace
}  // namespace exotune::link::test

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  // Can this machine make namespaces and a veth pair? If not: SKIPPED (77), never passed.
  if (geteuid() != 0) {
    std::fprintf(stderr, "SKIPPED: network namespaces need root\n");
    return 77;
  }
  {
    exotune::link::test::Netns probe;
    if (!probe.ok()) {
      std::fprintf(stderr, "SKIPPED: cannot create network namespaces and a veth pair\n");
      return 77;
    }
  }
  return RUN_ALL_TESTS();
}
