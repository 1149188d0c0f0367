// The bench tools of exotune-controller, run as the real executable (issue 4 fixes
// their command lines and output formats: other tools rely on them).
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <sstream>

#include "subprocess.hpp"

namespace {

using exotune::test::Run;
using exotune::test::RunResult;
using nlohmann::json;

const std::string kExe = EXOTUNE_CONTROLLER_EXE;

RunResult Tool(std::vector<std::string> args, const std::string& input = "") {
  args.insert(args.begin(), kExe);
  return Run(args, input);
}

std::vector<json> JsonLines(const std::string& out) {
  std::vector<json> v;
  std::istringstream in(out);
  std::string line;
  while (std::getline(in, line)) v.push_back(json::parse(line));
  return v;
}

std::vector<std::string> Encode(const std::string& p, const std::string& t = "0") {
  return {"can-encode", "--id", "1", "--p", p, "--v", "0", "--kp", "0", "--kd", "0", "--t", t};
}

TEST(CanEncodeTool, PrintsTheIssueExampleForTheZeroCommand) {
  const RunResult r = Tool(Encode("0"));
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.out, "001#7FFF7FF0000007FF\n");
}

TEST(CanEncodeTool, ProfileSelectsTheScaling) {
  std::vector<std::string> a = Encode("0");
  a.insert(a.end(), {"--profile", "ak80-9-tmcc"});
  const RunResult r = Tool(a);
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.out, "001#8000800000000800\n");
}

TEST(CanEncodeTool, NonFiniteArgumentExitsTwoWithMessage) {
  for (const char* bad : {"nan", "inf", "-inf", "NaN", "1e999"}) {
    const RunResult r = Tool(Encode("0", bad));
    EXPECT_EQ(r.status, 2) << bad;
    EXPECT_TRUE(r.out.empty()) << r.out;
    EXPECT_NE(r.err.find("--t"), std::string::npos) << r.err;
  }
}

TEST(CanEncodeTool, InvalidArgumentsExitTwo) {
  EXPECT_EQ(Tool(Encode("abc")).status, 2);
  EXPECT_EQ(Tool(Encode("1.5x")).status, 2);
  EXPECT_EQ(Tool(Encode("13")).status, 2);  // outside +-12.5 rad
  EXPECT_EQ(Tool({"can-encode", "--id", "0", "--p", "0", "--v", "0", "--kp", "0", "--kd", "0",
                  "--t", "0"})
                .status,
            2);
  EXPECT_EQ(Tool({"can-encode", "--id", "1", "--p", "0"}).status, 2);  // missing flags
  std::vector<std::string> a = Encode("0");
  a.insert(a.end(), {"--profile", "nope"});
  const RunResult r = Tool(a);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("ak80-9-tmcc"), std::string::npos);  // lists the known profiles
}

TEST(CanEncodeTool, ClampFlagClampsAndWarns) {
  std::vector<std::string> a = Encode("13");
  a.push_back("--clamp");
  const RunResult r = Tool(a);
  EXPECT_EQ(r.status, 0);
  EXPECT_EQ(r.out, "001#FFFE7FF0000007FF\n");
  EXPECT_NE(r.err.find("clamped"), std::string::npos);
}

TEST(CanDecodeTool, DecodesAllThreeLineFormatsAsReplies) {
  const RunResult r = Tool({"can-decode", "--as", "reply", "--json"},
                           "(1700000000.000001) can0 001#0180008008001900\n"
                           "  can0  001   [8]  01 80 00 80 08 00 19 00\n"
                           "001#0180008008001900\n");
  EXPECT_EQ(r.status, 0) << r.err;
  const auto lines = JsonLines(r.out);
  ASSERT_EQ(lines.size(), 3u);
  for (const json& j : lines) {
    EXPECT_EQ(j["can_id"], 1);
    EXPECT_EQ(j["kind"], "mit_reply");
    EXPECT_EQ(j["motor_id"], 1);
    EXPECT_NEAR(j["position_rad"].get<double>(), 0.0001907377737087046, 1e-12);
    EXPECT_NEAR(j["velocity_rad_s"].get<double>(), 0.012210012210012167, 1e-12);
    EXPECT_NEAR(j["torque_Nm"].get<double>(), 0.00439560439560438, 1e-12);
    EXPECT_EQ(j["temperature_C"], 25.0);
    EXPECT_EQ(j["error_code"], 0);
  }
}

TEST(CanDecodeTool, ProfileChangesTemperatureAndVelocity) {
  const RunResult r = Tool({"can-decode", "--as", "reply", "--json", "--profile", "ak80-9-man1015"},
                           "001#018000FFF8001900\n");
  EXPECT_EQ(r.status, 0) << r.err;
  const auto lines = JsonLines(r.out);
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_EQ(lines[0]["temperature_C"], -15.0);
  EXPECT_NEAR(lines[0]["velocity_rad_s"].get<double>(), 50.0, 1e-9);
}

TEST(CanDecodeTool, DecodesCommandsAndSpecialFrames) {
  const RunResult r = Tool({"can-decode", "--as", "command", "--json"},
                           "001#7FFF7FF0000007FF\n001#FFFFFFFFFFFFFFFD\n");
  EXPECT_EQ(r.status, 0) << r.err;
  const auto lines = JsonLines(r.out);
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_EQ(lines[0]["kind"], "mit_command");
  EXPECT_NEAR(lines[0]["position_rad"].get<double>(), 0.0, 0.001);
  EXPECT_NEAR(lines[0]["kp"].get<double>(), 0.0, 1e-9);
  EXPECT_NEAR(lines[0]["kd"].get<double>(), 0.0, 1e-9);
  EXPECT_NEAR(lines[0]["torque_Nm"].get<double>(), 0.0, 0.01);
  EXPECT_EQ(lines[1]["kind"], "special");
  EXPECT_EQ(lines[1]["special"], "exit");
  EXPECT_EQ(lines[1]["motor_id"], 1);
}

TEST(CanDecodeTool, RejectedLinesAreReportedAndExitTwo) {
  const RunResult r = Tool({"can-decode", "--as", "reply", "--json"},
                           "garbage\n001#0180\n001#0180008008001900\n00000001#0180008008001900\n");
  EXPECT_EQ(r.status, 2);
  const auto lines = JsonLines(r.out);
  ASSERT_EQ(lines.size(), 4u);
  EXPECT_TRUE(lines[0].contains("rejected"));
  EXPECT_TRUE(lines[1].contains("rejected"));
  EXPECT_EQ(lines[2]["kind"], "mit_reply");  // a good line among bad ones still decodes
  EXPECT_TRUE(lines[3].contains("rejected"));
}

TEST(CanDecodeTool, TextOutputNamesTheErrorCode) {
  const RunResult r = Tool({"can-decode", "--as", "reply"}, "001#0180008008001901\n");
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("mit_reply motor 1"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("over-temperature"), std::string::npos) << r.out;
}

TEST(CanDecodeTool, BadUsageExitsTwo) {
  EXPECT_EQ(Tool({"can-decode"}).status, 2);
  EXPECT_EQ(Tool({"can-decode", "--as", "both"}).status, 2);
  EXPECT_EQ(Tool({"can-decode", "--as", "reply", "--profile", "x"}).status, 2);
  EXPECT_EQ(Tool({"no-such-tool"}).status, 2);
}

std::string FromHex(const std::string& hex) {
  std::string s;
  for (std::size_t i = 0; i + 1 < hex.size(); i += 2) {
    s.push_back(static_cast<char>(std::stoi(hex.substr(i, 2), nullptr, 16)));
  }
  return s;
}

const std::string kSensor = "7565801C0E043F80000000000000BF8000000E053F000000BE800000400000005638";
const std::string kFilter = "75658218081000020001000010053DCCCCCDBE4CCCCD4040000000016A9C";

TEST(MipDecodeTool, PrintsOneObjectPerPacketAndPerRejectedStretch) {
  std::string bad = FromHex(kSensor);
  bad[12] = static_cast<char>(bad[12] ^ 0x40);
  const RunResult r =
      Tool({"mip-decode", "--json"}, FromHex(kSensor) + "\x01\x02\x03" + FromHex(kFilter) + bad);
  EXPECT_EQ(r.status, 2) << r.err;
  const auto lines = JsonLines(r.out);
  ASSERT_EQ(lines.size(), 4u) << r.out;
  EXPECT_EQ(lines[0]["descriptor_set"], 0x80);
  ASSERT_EQ(lines[0]["fields"].size(), 2u);
  EXPECT_EQ(lines[0]["fields"][0]["descriptor"], 4);
  EXPECT_EQ(lines[0]["fields"][0]["name"], "scaled_accel");
  EXPECT_EQ(lines[0]["fields"][0]["values"], json::parse("[1.0, 0.0, -1.0]"));
  EXPECT_EQ(lines[1]["rejected"], "no sync");
  EXPECT_EQ(lines[1]["skipped_bytes"], 3);
  EXPECT_EQ(lines[2]["descriptor_set"], 0x82);
  EXPECT_EQ(lines[2]["fields"][0]["name"], "filter_status");
  EXPECT_EQ(lines[2]["fields"][0]["values"], json::parse("[2, 1, 0]"));
  EXPECT_EQ(lines[2]["fields"][1]["values"][3], 1);
  EXPECT_EQ(lines[3]["rejected"], "bad checksum");
  EXPECT_EQ(lines[3]["skipped_bytes"], 34);
}

TEST(MipDecodeTool, CleanStreamExitsZero) {
  const RunResult r = Tool({"mip-decode"}, FromHex(kSensor) + FromHex(kFilter));
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("scaled_gyro"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("filter_euler"), std::string::npos) << r.out;
}

TEST(MipDecodeTool, EmptyInputPrintsNothing) {
  const RunResult r = Tool({"mip-decode", "--json"}, "");
  EXPECT_EQ(r.status, 0);
  EXPECT_TRUE(r.out.empty());
}

}  // namespace
