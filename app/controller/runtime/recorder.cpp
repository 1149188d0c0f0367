#include "runtime/recorder.hpp"

#include <chrono>
#include <stdexcept>
#include <vector>

#include "replay_log.hpp"

namespace exotune::runtime {

InputRecorder::InputRecorder(const std::string& path, double rate_hz)
    : path_(path),
      params_path_(path + std::string(replay::kParamsSidecarSuffix)),
      queue_(std::make_unique<RecordQueue>()),
      params_queue_(std::make_unique<ParamRecordQueue>()) {
  f_ = std::fopen(path.c_str(), "w");
  if (!f_) throw std::runtime_error("cannot create the input log " + path);
  params_f_ = std::fopen(params_path_.c_str(), "w");
  if (!params_f_) {
    std::fclose(f_);
    f_ = nullptr;
    throw std::runtime_error("cannot create the input log's " + params_path_);
  }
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
  // The sets first, so the sidecar has every version the rows written so far refer to.
  std::vector<char> sets;
  ParamRecord set;
  while (params_queue_->TryPop(&set)) {
    const std::size_t at = sets.size();
    sets.resize(at + replay::kMaxParamRecordChars);
    const double t_s = set.t_us > 0 ? static_cast<double>(set.t_us) * 1e-6 : -1.0;
    sets.resize(at + replay::FormatParamRecord(set.version, t_s, set.crossfade_s, set.params,
                                               sets.data() + at, replay::kMaxParamRecordChars));
  }
  if (!sets.empty() && params_f_ &&
      (std::fwrite(sets.data(), 1, sets.size(), params_f_) != sets.size() ||
       std::fflush(params_f_) != 0))
    failed_ = true;

  std::vector<char> out;
  out.reserve(64 * 1024);
  RecordRow row;
  controller::ControllerOutput o{};
  char line[replay::kMaxRecordRowChars];
  while (queue_->TryPop(&row)) {
    o.side[0].tau_cmd_Nm = row.tau_cmd_Nm[0];
    o.side[1].tau_cmd_Nm = row.tau_cmd_Nm[1];
    o.limit = row.limit;
    replay::LawEvents ev;
    ev.param_version = row.params_version;
    ev.mass_kg = row.mass_kg;
    ev.law_reset = row.law_reset;
    ev.fault_clear = row.fault_clear;
    ev.fault_raised = row.fault_raised;
    ev.ramp_frozen = row.ramp_frozen;
    const std::size_t n = replay::FormatRecordRow(
        row.input, row.dt_s, {row.loa_target, row.loa_rate_per_s}, ev, o, line, sizeof line);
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
  if (params_f_) {
    if (std::fclose(params_f_) != 0) failed_ = true;
    params_f_ = nullptr;
  }
}

}  // namespace exotune::runtime
