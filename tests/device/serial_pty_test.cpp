// The termios serial transport and the MIP stream over a real pseudo-terminal pair
// (openpty): a simulated GX5 on the master side writes real MIP bytes, the driver reads
// the slave side through PosixSerialPort exactly as it would read /dev/ttyACM0.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <pty.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <mutex>
#include <random>
#include <set>
#include <system_error>
#include <thread>
#include <vector>

#include "exotune/device/mip_stream.hpp"
#include "exotune/device/serial_port.hpp"
#include "exotune/device/sim/pty_wire.hpp"
#include "exotune/device/sim/sim_imu.hpp"

namespace exotune::device {
namespace {

using namespace std::chrono_literals;
using Bytes = std::vector<std::uint8_t>;

constexpr int kBaud = 921600;

// A pty pair; the slave is reopened by name by the code under test.
struct Pty {
  int master = -1;
  std::string slave_path;
  Pty() {
    int slave = -1;
    char name[256] = {};
    if (openpty(&master, &slave, name, nullptr, nullptr) != 0) {
      throw std::system_error(errno, std::generic_category(), "openpty");
    }
    slave_path = name;
    // Keep the slave open until the port under test has it, so the master never sees
    // a hang-up in between; closed by the tests that want the port to disappear.
    slave_keep = slave;
  }
  ~Pty() {
    if (master >= 0) close(master);
    if (slave_keep >= 0) close(slave_keep);
  }
  void WriteAll(const std::uint8_t* p, std::size_t n) const {
    while (n > 0) {
      const ssize_t w = write(master, p, n);
      if (w < 0) {
        if (errno == EAGAIN || errno == EINTR) continue;
        return;
      }
      p += w;
      n -= static_cast<std::size_t>(w);
    }
  }
  int slave_keep = -1;
};

// Serves a SimMipImu on the master side: answers commands from a thread.
class PtyImuServer {
 public:
  explicit PtyImuServer(Pty* pty, sim::SimMipImu* imu) : pty_(pty), imu_(imu) {
    thread_ = std::thread([this] { Serve(); });
  }
  ~PtyImuServer() {
    stop_ = true;
    thread_.join();
  }
  bool streaming() {
    std::lock_guard<std::mutex> l(mu_);
    return imu_->streaming();
  }
  // The device model, read under the server's lock.
  template <class F>
  auto With(F f) {
    std::lock_guard<std::mutex> l(mu_);
    return f(*imu_);
  }

 private:
  void Serve() {
    fcntl(pty_->master, F_SETFL, O_NONBLOCK);
    std::uint8_t buf[512];
    while (!stop_) {
      const ssize_t n = read(pty_->master, buf, sizeof buf);
      if (n <= 0) {
        std::this_thread::sleep_for(200us);
        continue;
      }
      Bytes out;
      {
        std::lock_guard<std::mutex> l(mu_);
        imu_->HandleHostBytes({buf, static_cast<std::size_t>(n)}, &out);
      }
      pty_->WriteAll(out.data(), out.size());
    }
  }
  Pty* pty_;
  sim::SimMipImu* imu_;
  std::mutex mu_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

TEST(PosixSerialPort, OpeningAMissingDeviceThrowsWithItsPath) {
  try {
    PosixSerialPort port("/dev/does-not-exist-exotune", kBaud);
    FAIL() << "no exception";
  } catch (const std::system_error& e) {
    EXPECT_NE(std::string(e.what()).find("/dev/does-not-exist-exotune"), std::string::npos);
  }
  Pty pty;
  EXPECT_THROW(PosixSerialPort(pty.slave_path, 12345), std::system_error);  // bad baud
}

TEST(PosixSerialPort, RawModePassesEveryByteValueUnchanged) {
  Pty pty;
  PosixSerialPort port(pty.slave_path, kBaud);
  Bytes all(256);
  for (int i = 0; i < 256; ++i) all[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(i);
  pty.WriteAll(all.data(), all.size());
  Bytes got;
  std::uint8_t buf[64];
  while (got.size() < all.size()) {
    std::size_t n = 0;
    const Status s = port.Read(buf, &n, Deadline::In(1s));
    ASSERT_TRUE(s.ok()) << ToString(s.code);
    got.insert(got.end(), buf, buf + n);
  }
  EXPECT_EQ(got, all);  // 0x03, 0x0D, 0x11, 0x13, 0x7F... untouched
  // And the other way.
  ASSERT_TRUE(port.Write(all, Deadline::In(1s)).ok());
  Bytes back;
  while (back.size() < all.size()) {
    const ssize_t n = read(pty.master, buf, sizeof buf);
    ASSERT_GT(n, 0);
    back.insert(back.end(), buf, buf + n);
  }
  EXPECT_EQ(back, all);
}

TEST(PosixSerialPort, ReadTimesOutAtTheDeadline) {
  Pty pty;
  PosixSerialPort port(pty.slave_path, kBaud);
  std::uint8_t buf[8];
  std::size_t n = 99;
  const auto t0 = Clock::now();
  const Status s = port.Read(buf, &n, Deadline::In(30ms));
  const auto waited = Clock::now() - t0;
  EXPECT_EQ(s.code, StatusCode::kTimeout);
  EXPECT_EQ(n, 0u);
  EXPECT_GE(waited, 29ms);
  EXPECT_LT(waited, 500ms);
}

TEST(PosixSerialPort, DisappearingPortIsReportedAsClosed) {
  Pty pty;
  PosixSerialPort port(pty.slave_path, kBaud);
  close(pty.master);
  pty.master = -1;
  std::uint8_t buf[8];
  std::size_t n = 0;
  const Status s = port.Read(buf, &n, Deadline::In(1s));
  EXPECT_EQ(s.code, StatusCode::kClosed) << ToString(s.code);
}

// PtyWire: the device end of a pty (sim-rig's IMUs), against the host's termios port.
TEST(PtyWire, BytesPassBothWaysAFullTtyIsReportedAndAHangUpIsAnUnplug) {
  sim::PtyWire wire;
  PosixSerialPort host(wire.slave_path(), kBaud);
  std::vector<std::uint8_t> all(256);
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = std::uint8_t(i);  // every byte value
  ASSERT_TRUE(wire.Write(all, Deadline::In(1s)).ok());
  std::vector<std::uint8_t> got;
  std::uint8_t buf[512];
  while (got.size() < all.size()) {
    std::size_t n = 0;
    ASSERT_TRUE(host.Read(buf, &n, Deadline::In(1s)).ok());
    got.insert(got.end(), buf, buf + n);
  }
  EXPECT_EQ(got, all);
  ASSERT_TRUE(host.Write(all, Deadline::In(1s)).ok());
  got.clear();
  while (got.size() < all.size()) {
    std::size_t n = 0;
    ASSERT_TRUE(wire.Read(buf, &n, Deadline::In(1s)).ok());
    got.insert(got.end(), buf, buf + n);
  }
  EXPECT_EQ(got, all);
  // A host that does not read: WriteSome takes what fits, then says so without waiting;
  // Write times out at its deadline.
  std::vector<std::uint8_t> big(1 << 20, 0x55);
  std::size_t written = 0;
  ASSERT_TRUE(wire.WriteSome(big, &written).ok());
  EXPECT_GT(written, 0u);
  EXPECT_LT(written, big.size());
  EXPECT_EQ(wire.Write(big, Deadline::In(50ms)).code, StatusCode::kTimeout);
  wire.HangUp();
  EXPECT_TRUE(wire.hung_up());
  EXPECT_EQ(wire.Write(all, Deadline::Now()).code, StatusCode::kClosed);
  // The host drains what was sent, then sees the unplug.
  Status s;
  for (int i = 0; i < 10000; ++i) {
    std::size_t n = 0;
    s = host.Read(buf, &n, Deadline::In(1s));
    if (!s.ok()) break;
  }
  EXPECT_EQ(s.code, StatusCode::kClosed) << ToString(s.code);
}

TEST(MipStream, StartupSequenceIsAcknowledgedAndStartsStreaming) {
  Pty pty;
  PosixSerialPort port(pty.slave_path, kBaud);
  sim::SimMipImu imu;
  PtyImuServer server(&pty, &imu);
  MipStream stream(&port);
  std::string step;
  const Status s = ConfigureGx5(stream, {}, 500ms, &step);
  ASSERT_TRUE(s.ok()) << ToString(s.code) << " at " << step;
  EXPECT_TRUE(server.streaming());
  EXPECT_EQ(imu.commands_seen, 7u);
}

TEST(MipStream, NackNamesTheStepThatFailed) {
  Pty pty;
  PosixSerialPort port(pty.slave_path, kBaud);
  sim::SimMipImu imu;
  imu.nack_command = 0x0A;
  PtyImuServer server(&pty, &imu);
  MipStream stream(&port);
  std::string step;
  EXPECT_EQ(ConfigureGx5(stream, {}, 500ms, &step).code, StatusCode::kNack);
  EXPECT_EQ(step, "filter message format");
  EXPECT_FALSE(server.streaming());
}

TEST(MipStream, SilentDeviceTimesOutAtTheFirstStep) {
  Pty pty;
  PosixSerialPort port(pty.slave_path, kBaud);
  sim::SimMipImu imu;
  imu.mute = true;
  PtyImuServer server(&pty, &imu);
  MipStream stream(&port);
  std::string step;
  const auto t0 = Clock::now();
  EXPECT_EQ(ConfigureGx5(stream, {}, 100ms, &step).code, StatusCode::kTimeout);
  EXPECT_LT(Clock::now() - t0, 1s);
  EXPECT_EQ(step, "ping");
}

// With a sample rate, the start-up asks for both base rates and derives the decimations
// from the replies: a GX5-25 (1 kHz IMU, 500 Hz filter) at the 250 Hz loop gets 4 and 2.
TEST(MipStream, StartupReadsTheBaseRatesAndDerivesTheDecimations) {
  Pty pty;
  PosixSerialPort port(pty.slave_path, kBaud);
  sim::SimMipImu imu;
  PtyImuServer server(&pty, &imu);
  MipStream stream(&port);
  Gx5StreamConfig cfg;
  cfg.sample_rate_hz = 250.0;
  std::string step;
  Gx5StartupInfo info;
  const Status s = ConfigureGx5(stream, cfg, 500ms, &step, &info);
  ASSERT_TRUE(s.ok()) << ToString(s.code) << " at " << step;
  EXPECT_TRUE(server.streaming());
  EXPECT_EQ(info.imu_base_rate_hz, 1000);
  EXPECT_EQ(info.filter_base_rate_hz, 500);
  EXPECT_EQ(info.imu_decimation, 4);
  EXPECT_EQ(info.filter_decimation, 2);
  server.With([](sim::SimMipImu& d) {
    EXPECT_EQ(d.commands_seen, 9u);
    ASSERT_EQ(d.imu_format.size(), 3u);
    ASSERT_EQ(d.filter_format.size(), 3u);
    for (const auto& e : d.imu_format) EXPECT_EQ(e.decimation, 4) << int(e.descriptor);
    for (const auto& e : d.filter_format) EXPECT_EQ(e.decimation, 2) << int(e.descriptor);
  });
  // Another device, another answer: a 800 Hz IMU base rate at 200 Hz gives 4.
  Pty pty2;
  PosixSerialPort port2(pty2.slave_path, kBaud);
  sim::SimMipImu imu2;
  imu2.imu_base_rate_hz = 800;
  imu2.filter_base_rate_hz = 400;
  PtyImuServer server2(&pty2, &imu2);
  MipStream stream2(&port2);
  cfg.sample_rate_hz = 200.0;
  ASSERT_TRUE(ConfigureGx5(stream2, cfg, 500ms, &step, &info).ok()) << step;
  EXPECT_EQ(info.imu_decimation, 4);
  EXPECT_EQ(info.filter_decimation, 2);
}

// A loop rate the device cannot deliver exactly is refused before anything streams, and
// the message names the base rate and the loop rate.
TEST(MipStream, BaseRateNotAMultipleOfTheLoopRateFailsTheStartupClearly) {
  struct Case {
    double rate_hz;
    const char* step_starts;
    const char* mentions;
  };
  for (const Case& c :
       {Case{1000.0, "get filter base rate", "500 Hz"}, Case{300.0, "get IMU base rate", "1000 Hz"},
        Case{333.3, "get IMU base rate", "333.3 Hz"}}) {
    Pty pty;
    PosixSerialPort port(pty.slave_path, kBaud);
    sim::SimMipImu imu;
    PtyImuServer server(&pty, &imu);
    MipStream stream(&port);
    Gx5StreamConfig cfg;
    cfg.sample_rate_hz = c.rate_hz;
    std::string step;
    EXPECT_EQ(ConfigureGx5(stream, cfg, 500ms, &step).code, StatusCode::kInvalid) << c.rate_hz;
    EXPECT_EQ(step.rfind(c.step_starts, 0), 0u) << step;
    EXPECT_NE(step.find(c.mentions), std::string::npos) << step;
    EXPECT_NE(step.find("not a whole multiple"), std::string::npos) << step;
    EXPECT_FALSE(server.streaming());
    server.With([](sim::SimMipImu& d) {
      EXPECT_TRUE(d.imu_format.empty()) << "no format is written after a refused rate";
    });
  }
}

// A device that does not know the command (NACK "unknown command") stops the start-up
// at that step rather than streaming at a guessed rate.
TEST(MipStream, BaseRateNackNamesTheStep) {
  Pty pty;
  PosixSerialPort port(pty.slave_path, kBaud);
  sim::SimMipImu imu;
  imu.nack_command = mip::kCmdGetFilterBaseRate;
  PtyImuServer server(&pty, &imu);
  MipStream stream(&port);
  Gx5StreamConfig cfg;
  cfg.sample_rate_hz = 250.0;
  std::string step;
  EXPECT_EQ(ConfigureGx5(stream, cfg, 500ms, &step).code, StatusCode::kNack);
  EXPECT_EQ(step, "get filter base rate");
  EXPECT_FALSE(server.streaming());
}

// What the simulated IMU sent, and what must (not) come out of the parser.
struct Script {
  std::vector<double> good_sensor_t, good_filter_t;
  std::set<double> bad_t;
};

// Streams `n` samples at `rate_hz` with garbage, bad checksums, truncated packets and
// random write splits; returns what it sent.
Script StreamSamples(const Pty& pty, int n, double rate_hz, std::uint32_t seed, double t0_s) {
  Script sc;
  sim::SimMipImu imu;
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> byte(0, 255), split(1, 48);
  const auto period =
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / rate_hz));
  auto next = Clock::now();
  Bytes out;
  for (int i = 0; i < n; ++i) {
    out.clear();
    sim::ImuTruth t;
    t.t_s = t0_s + i / rate_hz;
    t.gyro_rad_s = {std::sin(i * 0.01), 0.1, -0.2};
    t.pitch_rad = 0.3 * std::sin(i * 0.02);
    if (i % 5 == 0) {  // line noise between packets
      for (int g = 0; g < 1 + i % 13; ++g) out.push_back(static_cast<std::uint8_t>(byte(rng)));
    }
    Bytes pk;
    imu.EncodeSampleAlways(t, &pk);
    const std::size_t sensor_len = 6 + pk[3];
    if (i % 7 == 3) {  // one flipped payload byte in the sensor packet
      pk[4 + static_cast<std::size_t>(byte(rng)) % (sensor_len - 6)] ^= 0x10;
      sc.bad_t.insert(t.t_s);
    } else {
      sc.good_sensor_t.push_back(t.t_s);
    }
    if (i % 11 == 5) {  // the filter packet cut short
      const std::size_t filter_len = pk.size() - sensor_len;
      pk.resize(sensor_len + 1 + static_cast<std::size_t>(byte(rng)) % (filter_len - 1));
      if (i % 7 != 3) sc.bad_t.insert(t.t_s + 1e6);  // marker: filter of this sample lost
    } else {
      sc.good_filter_t.push_back(t.t_s);
    }
    out.insert(out.end(), pk.begin(), pk.end());
    for (std::size_t k = 0; k < out.size();) {
      const std::size_t m =
          std::min<std::size_t>(static_cast<std::size_t>(split(rng)), out.size() - k);
      pty.WriteAll(out.data() + k, m);
      k += m;
      if (split(rng) > 40) std::this_thread::sleep_for(50us);  // force split reads
    }
    next += period;
    std::this_thread::sleep_until(next);
  }
  return sc;
}

void StreamAndCheck(int n, double rate_hz, std::uint32_t seed) {
  Pty pty;
  PosixSerialPort port(pty.slave_path, kBaud);
  MipStream stream(&port);
  std::atomic<bool> done{false};
  Script sc;
  std::thread writer([&] {
    sc = StreamSamples(pty, n, rate_hz, seed, 1000.0);
    done = true;
  });
  std::vector<double> sensor_t, filter_t;
  std::size_t reads = 0;
  mip::Event ev;
  // In a lambda so a failed ASSERT still joins the writer below.
  auto read_all = [&] {
    for (;;) {
      const Status s = stream.Pump(Deadline::In(200ms));
      if (s.ok()) ++reads;
      while (stream.Next(&ev)) {
        if (ev.kind != mip::Event::Kind::kPacket) continue;
        mip::ImuData d;
        ASSERT_TRUE(mip::ExtractImuData(ev.packet, &d));
        if (d.sensor_time) {
          ASSERT_TRUE(d.accel_g && d.gyro_rad_s);
          sensor_t.push_back(d.sensor_time->tow_s);
        }
        if (d.filter_time) {
          ASSERT_TRUE(d.filter_status && d.filter_euler);
          EXPECT_TRUE(d.filter_euler->valid);
          filter_t.push_back(d.filter_time->tow_s);
        }
      }
      if (done && s.code == StatusCode::kTimeout) break;
      ASSERT_TRUE(s.ok() || s.code == StatusCode::kTimeout) << ToString(s.code);
    }
  };
  read_all();
  writer.join();
  // Nothing valid lost, in order, and nothing invalid got through.
  EXPECT_EQ(sensor_t, sc.good_sensor_t);
  EXPECT_EQ(filter_t, sc.good_filter_t);
  EXPECT_GE(stream.stats().bad_checksums, static_cast<std::uint64_t>(n / 7));
  EXPECT_GT(reads, static_cast<std::size_t>(n / 2));  // the bytes really came split
  EXPECT_EQ(stream.stats().valid_packets, sc.good_sensor_t.size() + sc.good_filter_t.size());
}

TEST(MipStream, NothingValidLostNothingInvalidAcceptedAt1kHz) { StreamAndCheck(1000, 1000.0, 1); }

TEST(MipStream, NothingValidLostNothingInvalidAcceptedAt250Hz) { StreamAndCheck(300, 250.0, 2); }

}  // namespace
}  // namespace exotune::device
