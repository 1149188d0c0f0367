// Per-stage latency trace of the telemetry path (issue 5), off unless the environment
// variable EXOTUNE_LINK_TRACE names a file prefix: each process then writes lines
// "STAGE SEQ T_US THREAD" to PREFIX.<pid> (CLOCK_MONOTONIC µs; SEQ = the tick counter).
// Stages: tick (the tick's wake, t_sample_us), push (PushTelemetry or PublishTelemetry
// called), txpop (the tx thread took it: PushTelemetry only), written (dds_write
// returned), rx (the console took it from DDS). app/link/README.md "Measured" joins them
// by SEQ. Off, it costs one branch per sample; never called from the real-time thread.
#pragma once

#include <pthread.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <mutex>
#include <string>

namespace exotune::link::detail {

class StageTrace {
 public:
  static StageTrace& Get() {
    static StageTrace t;
    return t;
  }
  bool on() const { return f_ != nullptr; }
  void Note(const char* stage, std::uint64_t seq, std::uint64_t t_us) {
    if (f_ == nullptr) return;
    char name[16] = "?";
    pthread_getname_np(pthread_self(), name, sizeof name);
    std::lock_guard lock(mu_);
    std::fprintf(f_, "%s %llu %llu %s\n", stage, static_cast<unsigned long long>(seq),
                 static_cast<unsigned long long>(t_us), name);
    if (++lines_ % 64 == 0) std::fflush(f_);
  }
  ~StageTrace() {
    if (f_ != nullptr) std::fclose(f_);
  }

 private:
  StageTrace() {
    const char* p = std::getenv("EXOTUNE_LINK_TRACE");
    if (p == nullptr || p[0] == '\0') return;
    f_ = std::fopen((std::string(p) + "." + std::to_string(getpid())).c_str(), "w");
  }
  std::FILE* f_ = nullptr;
  std::mutex mu_;
  unsigned long lines_ = 0;
};

}  // namespace exotune::link::detail
