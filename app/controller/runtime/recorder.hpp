// --record-inputs FILE: the law's inputs of every tick, in the replay log format
// (app/design/REPLAY.md, writer app/design/replay_log.hpp), written by a thread of its
// own so the loop never touches the disk. The loop pushes RecordRows into a lock-free
// queue (DeviceRuntime::SetRecordQueue); this thread formats and writes them. The
// parameter sets the law is given come through a second queue into the sidecar
// FILE.params.jsonl (the log's param_version column refers to them). A full queue (the
// disk stalled for ~30 s) drops rows, which is counted and reported: such a log is no
// longer a faithful replay.
#pragma once

#include <atomic>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>
#include <thread>

#include "runtime/device_runtime.hpp"

namespace exotune::runtime {

class InputRecorder {
 public:
  // Opens FILE and its sidecar and writes the header (throws std::runtime_error naming
  // the file).
  InputRecorder(const std::string& path, double rate_hz);
  ~InputRecorder();  // Stop()
  RecordQueue& queue() { return *queue_; }
  ParamRecordQueue& params_queue() { return *params_queue_; }
  const std::string& params_path() const { return params_path_; }
  void Start();
  // Writes what is left in the queue, then closes the file.
  void Stop();
  std::uint64_t rows_written() const { return rows_.load(); }
  std::uint64_t dropped() const { return queue_->dropped() + params_queue_->dropped(); }
  bool write_failed() const { return failed_.load(); }

 private:
  void Drain();
  std::string path_, params_path_;
  std::FILE* f_ = nullptr;
  std::FILE* params_f_ = nullptr;
  std::unique_ptr<RecordQueue> queue_;
  std::unique_ptr<ParamRecordQueue> params_queue_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> rows_{0};
  std::atomic<bool> failed_{false};
};

}  // namespace exotune::runtime
