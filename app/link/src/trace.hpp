// Per-stage latency trace of the telemetry path (issue 5), off unless the environment
// variable EXOTUNE_LINK_TRACE names a file prefix: each process then writes lines
// "STAGE SEQ T_US THREAD" to PREFIX.<pid> (CLOCK_MONOTONIC µs; SEQ = the tick counter).
// Stages: tick (the tick's wake, t_sample_us), push (PushTelemetry or PublishTelemetry
// called), txpop (the tx thread took it: PushTelemetry only), written (dds_write
// returned), rx (the console took it from DDS). app/link/README.md "Measured" joins them
// by SEQ. On, a note is a store into memory taken at start (the first 2^20 notes); the
// file is written at exit, so tracing adds no system call to the path it measures. Off,
// it costs one branch per sample. Never called from the real-time thread.
#pragma once

#include <pthread.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>

namespace exotune::link::detail {

class StageTrace {
 public:
  static StageTrace& Get() {
    static StageTrace t;
    return t;
  }
  bool on() const { return notes_ != nullptr; }
  // `stage` must be a string literal (it is kept, not copied).
  void Note(const char* stage, std::uint64_t seq, std::uint64_t t_us) {
    if (notes_ == nullptr) return;
    const std::size_t i = next_.fetch_add(1, std::memory_order_relaxed);
    if (i >= kMax) return;
    thread_local char name[16] = {};
    if (name[0] == '\0' && pthread_getname_np(pthread_self(), name, sizeof name) != 0)
      name[0] = '?';
    Entry& e = notes_[i];
    e.stage = stage;
    e.seq = seq;
    e.t_us = t_us;
    for (std::size_t k = 0; k < sizeof name; ++k) e.thread[k] = name[k];
    e.done.store(true, std::memory_order_release);
  }
  ~StageTrace() {
    if (notes_ == nullptr) return;
    std::FILE* f = std::fopen(path_.c_str(), "w");
    if (f == nullptr) return;
    const std::size_t n = std::min(next_.load(), kMax);
    for (std::size_t i = 0; i < n; ++i) {
      const Entry& e = notes_[i];
      if (!e.done.load(std::memory_order_acquire)) continue;
      std::fprintf(f, "%s %llu %llu %.16s\n", e.stage, static_cast<unsigned long long>(e.seq),
                   static_cast<unsigned long long>(e.t_us), e.thread);
    }
    std::fclose(f);
  }

 private:
  static constexpr std::size_t kMax = std::size_t(1) << 20;
  struct Entry {
    const char* stage = nullptr;
    std::uint64_t seq = 0, t_us = 0;
    char thread[16] = {};
    std::atomic<bool> done{false};
  };
  StageTrace() {
    const char* p = std::getenv("EXOTUNE_LINK_TRACE");
    if (p == nullptr || p[0] == '\0') return;
    path_ = std::string(p) + "." + std::to_string(getpid());
    notes_ = std::make_unique<Entry[]>(kMax);
  }
  std::string path_;
  std::unique_ptr<Entry[]> notes_;
  std::atomic<std::size_t> next_{0};
};

}  // namespace exotune::link::detail
