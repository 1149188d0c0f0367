// The text forms the bench tools read and print (cansend and candump syntax).
#include "exotune/device/can_text.hpp"

#include <gtest/gtest.h>

namespace exotune::device {
namespace {

TEST(CanText, FormatsStandardExtendedAndRemoteFrames) {
  CanFrame f;
  f.id = 0x1;
  f.dlc = 3;
  f.data = {0xAB, 0x01, 0xFF};
  EXPECT_EQ(FormatCansend(f), "001#AB01FF");
  f.extended = true;
  f.id = 0x2901;
  EXPECT_EQ(FormatCansend(f), "00002901#AB01FF");
  f.rtr = true;
  EXPECT_EQ(FormatCansend(f), "00002901#R3");  // a remote frame keeps its DLC
}

TEST(CanText, ParsesBareCansendSyntax) {
  const ParsedCanLine r = ParseCanLine("001#0102030405060708");
  ASSERT_TRUE(r.ok()) << r.error;
  EXPECT_EQ(r.frame.id, 1u);
  EXPECT_FALSE(r.frame.extended);
  EXPECT_EQ(r.frame.dlc, 8);
  EXPECT_EQ(r.frame.data[7], 0x08);
}

TEST(CanText, ParsesCandumpLogSyntax) {
  const ParsedCanLine r = ParseCanLine("(1700000000.123456) can0 002#DEADBEEF\n");
  ASSERT_TRUE(r.ok()) << r.error;
  EXPECT_EQ(r.frame.id, 2u);
  EXPECT_EQ(r.frame.dlc, 4);
  EXPECT_EQ(r.frame.data[0], 0xDE);
}

TEST(CanText, ParsesCandumpDefaultSyntax) {
  const ParsedCanLine r = ParseCanLine("  can0  001   [8]  01 80 00 80 08 00 19 00");
  ASSERT_TRUE(r.ok()) << r.error;
  EXPECT_EQ(r.frame.id, 1u);
  EXPECT_EQ(r.frame.dlc, 8);
  EXPECT_EQ(r.frame.data[6], 0x19);
  const ParsedCanLine ts = ParseCanLine(" (1700000000.1)  can1  00002968   [2]  0A 0B");
  ASSERT_TRUE(ts.ok()) << ts.error;
  EXPECT_TRUE(ts.frame.extended);
  EXPECT_EQ(ts.frame.id, 0x2968u);
  const ParsedCanLine rtr = ParseCanLine("can0  123   [0]  remote request");
  ASSERT_TRUE(rtr.ok()) << rtr.error;
  EXPECT_TRUE(rtr.frame.rtr);
}

// Found by the fuzzer: a remote frame's DLC was lost between candump and cansend syntax.
TEST(CanText, RemoteFrameKeepsItsLengthThroughCansendSyntax) {
  const ParsedCanLine rtr = ParseCanLine("001 [8] remote request");
  ASSERT_TRUE(rtr.ok()) << rtr.error;
  EXPECT_EQ(FormatCansend(rtr.frame), "001#R8");
  const ParsedCanLine back = ParseCanLine("001#R8");
  ASSERT_TRUE(back.ok()) << back.error;
  EXPECT_EQ(back.frame, rtr.frame);
  EXPECT_FALSE(ParseCanLine("001#R9").ok());
}

TEST(CanText, RefusesMalformedLinesWithAReason) {
  for (const char* bad :
       {"", "hello", "01#00", "001#0", "001#GG", "001#000102030405060708", "800#00", "001##100",
        "can0 001 [8] 01 02", "can0 001 [9] 00", "can0 001 [2] 01 02 03", "001#00 extra"}) {
    const ParsedCanLine r = ParseCanLine(bad);
    EXPECT_FALSE(r.ok()) << "'" << bad << "' parsed";
    EXPECT_FALSE(r.error.empty());
  }
}

}  // namespace
}  // namespace exotune::device
