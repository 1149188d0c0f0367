// LoopInbox: the loop takes one command per tick boundary and its verdict is the ack;
// a command the loop never takes is withdrawn (never applied later); e-stops count once.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <exotune/link/server.hpp>
#include <thread>

namespace exotune::link {
namespace {

using namespace std::chrono_literals;

TEST(LoopInbox, ApplyReturnsTheLoopsVerdictFromTheTickBoundary) {
  LoopInbox inbox(500ms);
  std::atomic<bool> stop{false};
  std::thread loop([&] {
    while (!stop) {
      if (const LoopCommand* c = inbox.PendingCommand()) {
        LoopVerdict v;
        v.accepted = c->kind != CommandKind::kStart;
        v.reason = v.accepted ? Reason::kOk : Reason::kLoopRefused;
        v.text = "no";
        inbox.Complete(v);
      }
      std::this_thread::sleep_for(4ms);
    }
  });
  LoopCommand c;
  c.kind = CommandKind::kStop;
  EXPECT_TRUE(inbox.Apply(c).accepted);
  c.kind = CommandKind::kStart;
  const LoopVerdict v = inbox.Apply(c);
  EXPECT_FALSE(v.accepted);
  EXPECT_EQ(v.reason, Reason::kLoopRefused);
  stop = true;
  loop.join();
}

TEST(LoopInbox, CommandNotTakenInTimeIsWithdrawnAndNeverApplied) {
  LoopInbox inbox(20ms);
  LoopCommand c;
  c.kind = CommandKind::kSetLoa;
  const LoopVerdict v = inbox.Apply(c);  // no loop running
  EXPECT_FALSE(v.accepted);
  EXPECT_EQ(v.reason, Reason::kLoopTimeout);
  EXPECT_EQ(inbox.PendingCommand(), nullptr);  // a late loop finds nothing to apply
}

TEST(LoopInbox, EachEstopIsTakenExactlyOnce) {
  LoopInbox inbox;
  EXPECT_FALSE(inbox.TakeEstop());
  inbox.OnEstop();
  inbox.OnEstop();
  EXPECT_TRUE(inbox.TakeEstop());
  EXPECT_FALSE(inbox.TakeEstop());
}

TEST(LoopInbox, ConsoleLostOnlyAfterAConsoleWasPresent) {
  LoopInbox inbox;
  EXPECT_FALSE(inbox.console_lost());
  inbox.OnConsolePresence(true);
  EXPECT_FALSE(inbox.console_lost());
  inbox.OnConsolePresence(false);
  EXPECT_TRUE(inbox.console_lost());
  inbox.OnConsolePresence(true);
  EXPECT_FALSE(inbox.console_lost());
}

}  // namespace
}  // namespace exotune::link
