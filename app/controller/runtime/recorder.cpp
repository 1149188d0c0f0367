#include "runtime/recorder.hpp"

#include <chrono>
#include <stdexcept>
#include <vector>

#include "replay_log.hpp"

namespace exotune::runtime {

InputRecorder::InputRecorder(const std::string& path, double rate_hz)
    : path_(path), queue_(std::make_unique<RecordQueue>()) {
  f_ = std::fopen(path.c_str(), "w");
  if (!f_) throw std::runtime_error("cannot create the input log " + path);
  char buf[512];
  const std::size_t n = replay::FormatRecordHeader(rate_hz, buf, sizeof buf);
  if (n == 0 || std::fwrite(buf, 1, n, f_) != n)
    throw std::runtime_error("cannot write the input log " + path);
}

InputRecorder::~InputRecorder() { Stop(); }

void InputRecorder::Start() {
  thread_ = std::thread([this] {
    while (!stop_.load()) {
      Drain();
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    Drain();
  });
}

void InputRecorder::Drain() {
  std::vector<char> out;
  out.reserve(64 * 1024);
  RecordRow row;
  controller::ControllerOutput o{};
  char line[replay::kMaxRecordRowChars];
  while (queue_->TryPop(&row)) {
    o.side[0].tau_cmd_Nm = row.tau_cmd_Nm[0];
    o.side[1].tau_cmd_Nm = row.tau_cmd_Nm[1];
    const std::size_t n = replay::FormatRecordRow(
        row.input, row.dt_s, {row.loa_target, row.loa_rate_per_s}, o, line, sizeof line);
    out.insert(out.end(), line, line + n);
    ++rows_;
  }
  if (!out.empty() && f_ && std::fwrite(out.data(), 1, out.size(), f_) != out.size())
    failed_ = true;
}

void InputRecorder::Stop() {
  if (thread_.joinable()) {
    stop_ = true;
    thread_.join();
  }
  if (f_) {
    Drain();
    if (std::fclose(f_) != 0) failed_ = true;
    f_ = nullptr;
  }
}

}  // namespace exotune::runtime
