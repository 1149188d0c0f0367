// The bench tools of exotune-controller, run as the real executable (issue 4 fixes
// their command lines and output formats: other tools rely on them).
#include <gtest/gtest.h>

#include <fstream>
#include <functional>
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

TEST(CanDecodeTool, ShortCommandSaysACommandHasEightBytes) {
  const RunResult r = Tool({"can-decode", "--as", "command", "--json"}, "001#0102\n");
  EXPECT_EQ(r.status, 2);
  const auto lines = JsonLines(r.out);
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_EQ(lines[0]["rejected"], "data length 2: an MIT command has 8 bytes");
}

// --firmware-profile FILE (device/README.md "Firmware profile files").
const json kBenchProfile = {{"name", "ak80-9-bench"},
                            {"doc", "test"},
                            {"position_rad", {-12.5, 12.5}},
                            {"velocity_rad_s", {-30.0, 30.0}},
                            {"torque_Nm", {-18.0, 18.0}},
                            {"kp", {0.0, 500.0}},
                            {"kd", {0.0, 5.0}},
                            {"scaling", "katz"},
                            {"temperature_offset_C", -40},
                            {"reply_lengths", {8}},
                            {"reply_id", 0},
                            {"error_codes", "man1015"}};

std::string WriteProfile(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + "/" + name + ".json";
  std::ofstream(path) << text;
  return path;
}

TEST(FirmwareProfileFile, ACopyOfABuiltInProfileEncodesTheSameBytes) {
  json j = kBenchProfile;
  j["velocity_rad_s"] = {-25.64, 25.64};  // ak80-9-dfki-v2
  j["temperature_offset_C"] = 0;
  j["reply_lengths"] = {6, 8};
  j["reply_id"] = "any";
  j["error_codes"] = "man108";
  const std::string path = WriteProfile("dfki-v2", j.dump());
  std::vector<std::string> a = {"can-encode", "--id", "2",    "--p", "0.5", "--v", "-7",
                                "--kp",       "12",   "--kd", "0.8", "--t", "3.3"};
  std::vector<std::string> by_name = a, by_file = a;
  by_name.insert(by_name.end(), {"--profile", "ak80-9-dfki-v2"});
  by_file.insert(by_file.end(), {"--firmware-profile", path});
  const RunResult n = Tool(by_name), f = Tool(by_file);
  EXPECT_EQ(n.status, 0) << n.err;
  EXPECT_EQ(f.status, 0) << f.err;
  EXPECT_EQ(f.out, n.out);
  EXPECT_NE(f.out, Tool(a).out) << "the default profile's velocity range differs";
}

TEST(FirmwareProfileFile, RoundTripsThroughEncodeAndDecode) {
  const std::string path = WriteProfile("bench", kBenchProfile.dump());
  const RunResult e = Tool({"can-encode", "--id", "1", "--p", "1.25", "--v", "27", "--kp", "40",
                            "--kd", "1.5", "--t", "-6", "--firmware-profile", path});
  ASSERT_EQ(e.status, 0) << e.err;
  const RunResult d =
      Tool({"can-decode", "--as", "command", "--json", "--firmware-profile", path}, e.out);
  ASSERT_EQ(d.status, 0) << d.err;
  const auto c = JsonLines(d.out);
  ASSERT_EQ(c.size(), 1u);
  EXPECT_NEAR(c[0]["position_rad"].get<double>(), 1.25, 25.0 / 65535);
  EXPECT_NEAR(c[0]["velocity_rad_s"].get<double>(), 27.0, 60.0 / 4095) << "its +-30 rad/s range";
  EXPECT_NEAR(c[0]["kp"].get<double>(), 40.0, 500.0 / 4095);
  EXPECT_NEAR(c[0]["kd"].get<double>(), 1.5, 5.0 / 4095);
  EXPECT_NEAR(c[0]["torque_Nm"].get<double>(), -6.0, 36.0 / 4095);
  // 40 rad/s is inside the default profile's range but outside this one's.
  EXPECT_EQ(Tool({"can-encode", "--id", "1", "--p", "0", "--v", "40", "--kp", "0", "--kd", "0",
                  "--t", "0", "--firmware-profile", path})
                .status,
            2);
  // Replies: the temperature offset, the reply length and the fixed arbitration ID.
  const RunResult r = Tool({"can-decode", "--as", "reply", "--json", "--firmware-profile", path},
                           "000#018000FFF8004106\n000#018000FFF800\n001#018000FFF8004106\n");
  EXPECT_EQ(r.status, 2);
  const auto lines = JsonLines(r.out);
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_EQ(lines[0]["kind"], "mit_reply");
  EXPECT_EQ(lines[0]["temperature_C"], 25.0) << "byte 0x41 - 40";
  EXPECT_NEAR(lines[0]["velocity_rad_s"].get<double>(), 30.0, 1e-9);
  EXPECT_TRUE(lines[1].contains("rejected")) << "6 bytes: not a length of this profile";
  EXPECT_TRUE(lines[2].contains("rejected")) << "arbitration ID 1, not 0";
  const RunResult t =
      Tool({"can-decode", "--as", "reply", "--firmware-profile", path}, "000#018000FFF8004106\n");
  EXPECT_NE(t.out.find("MOSFET"), std::string::npos) << "the MAN1015 error list: " << t.out;
}

struct BadProfile {
  const char* name;
  std::string field, error;  // the message must name both
  std::function<void(json*)> edit;
};

TEST(FirmwareProfileFile, BadFilesAreClearErrorsNamingTheFieldWithStatusTwo) {
  const std::vector<BadProfile> cases = {
      {"unknown", "velocity_range", "unknown field", [](json* j) { (*j)["velocity_range"] = 1; }},
      {"missing", "reply_id", "missing", [](json* j) { j->erase("reply_id"); }},
      {"range", "velocity_rad_s", "outside",
       [](json* j) {
         (*j)["velocity_rad_s"] = {-50, 5000};
       }},
      {"order", "torque_Nm", "not below",
       [](json* j) {
         (*j)["torque_Nm"] = {18, -18};
       }},
      {"zero", "position_rad", "include zero",
       [](json* j) {
         (*j)["position_rad"] = {1, 12.5};
       }},
      {"offset", "temperature_offset_C", "not 0",
       [](json* j) { (*j)["temperature_offset_C"] = 7; }},
      {"length", "reply_lengths", "[6], [8] or [6, 8]",
       [](json* j) { (*j)["reply_lengths"] = {7}; }},
      {"id", "reply_id", "0..2047", [](json* j) { (*j)["reply_id"] = 4096; }},
      {"type", "kd max", "must be a number",
       [](json* j) {
         (*j)["kd"] = {0, "5"};
       }},
  };
  for (const BadProfile& c : cases) {
    json j = kBenchProfile;
    c.edit(&j);
    const std::string path = WriteProfile(std::string("bad-") + c.name, j.dump());
    for (const char* tool : {"can-encode", "can-decode"}) {
      std::vector<std::string> a = {tool, "--firmware-profile", path};
      if (std::string(tool) == "can-encode")
        a.insert(a.end(),
                 {"--id", "1", "--p", "0", "--v", "0", "--kp", "0", "--kd", "0", "--t", "0"});
      else
        a.insert(a.end(), {"--as", "reply"});
      const RunResult r = Tool(a);
      EXPECT_EQ(r.status, 2) << c.name << " " << tool;
      EXPECT_TRUE(r.out.empty()) << r.out;
      EXPECT_NE(r.err.find(path + ": " + c.field + ": "), std::string::npos) << r.err;
      EXPECT_NE(r.err.find(c.error), std::string::npos) << r.err;
    }
  }
  // Non-finite: JSON has no NaN or infinity; what looks like one is refused by field.
  std::string text = kBenchProfile.dump();
  const std::string v = "[-30.0,30.0]";
  ASSERT_NE(text.find(v), std::string::npos) << text;
  for (const char* lit : {"1e999", "NaN", "Infinity"}) {
    std::string t = text;
    t.replace(t.find(v), v.size(), std::string("[-30.0,") + lit + "]");
    const std::string path = WriteProfile(std::string("nonfinite-") + lit, t);
    const RunResult r = Tool({"can-decode", "--as", "reply", "--firmware-profile", path});
    EXPECT_EQ(r.status, 2) << lit;
    EXPECT_NE(r.err.find(path + ": velocity_rad_s: "), std::string::npos) << r.err;
  }
  const RunResult none =
      Tool({"can-decode", "--as", "reply", "--firmware-profile", "/nonexistent"});
  EXPECT_EQ(none.status, 2);
  EXPECT_NE(none.err.find("/nonexistent: cannot be read"), std::string::npos) << none.err;
  // --profile keeps working as before, and the two exclude each other.
  EXPECT_EQ(Tool({"can-decode", "--as", "reply", "--profile", "ak80-9-tmcc", "--firmware-profile",
                  WriteProfile("bench", kBenchProfile.dump())})
                .status,
            2);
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

// sim-rig's own errors (its hardware-mode use is device.hardware_mode_in_qemu: this
// host's kernel has no CAN).
TEST(SimRigTool, BadUsageAndAMissingInterfaceExitTwoWithTheReason) {
  EXPECT_EQ(Tool({"sim-rig", "--imu-dir", "/tmp"}).status, 2) << "--can is required";
  EXPECT_EQ(Tool({"sim-rig", "--can", "vcan0"}).status, 2) << "--imu-dir is required";
  EXPECT_EQ(Tool({"sim-rig", "--can", "vcan0", "--imu-dir", "/tmp", "--rate", "0"}).status, 2);
  EXPECT_EQ(Tool({"sim-rig", "--can", "vcan0", "--imu-dir", "/tmp", "--profile", "nope"}).status,
            2);
  const RunResult r = Tool({"sim-rig", "--can", "exotune-no-such-can", "--imu-dir",
                            ::testing::TempDir() + "/sim-rig-imu", "--duration", "1"});
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("exotune-no-such-can"), std::string::npos) << r.err;
}

TEST(DaemonFlags, ReplyTimeoutOutsideItsBoundsIsRefused) {
  for (const char* bad : {"3", "201", "nan", "x"}) {
    const RunResult r = Tool({"--sim", "--duration", "0.1", "--reply-timeout-ms", bad});
    EXPECT_EQ(r.status, 2) << bad;
    EXPECT_NE(r.err.find("--reply-timeout-ms"), std::string::npos) << bad << ": " << r.err;
  }
}

TEST(DaemonFlags, NonFiniteNumbersAreBadUsageNamingTheFlag) {
  // CLI11's Range lets NaN through: "--loa nan --start" had run with a NaN level target,
  // and "--overrun-fault-ms nan" latched the overrun fault at once.
  for (const char* flag :
       {"--rate", "--duration", "--mass", "--loa", "--status-every", "--overrun-fault-ms",
        "--reply-timeout-ms", "--loa-max", "--command-rate-limit"}) {
    for (const char* bad : {"nan", "inf", "-inf"}) {
      const RunResult r = Tool({"--sim", "--duration", "0.1", "--start", flag, bad});
      EXPECT_EQ(r.status, 2) << flag << " " << bad << ": " << r.err;
      EXPECT_NE(r.err.find(flag), std::string::npos) << flag << " " << bad << ": " << r.err;
    }
  }
  for (const char* flag : {"--rate", "--duration"}) {
    const RunResult r = Tool({"sim-rig", "--can", "vcan0", "--imu-dir", "/tmp", flag, "nan"});
    EXPECT_EQ(r.status, 2) << flag;
    EXPECT_NE(r.err.find(flag), std::string::npos) << flag << ": " << r.err;
  }
}
