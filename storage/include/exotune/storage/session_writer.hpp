// SessionWriter: what the console uses to log one session's events and telemetry.
//
// The session must go on when the database cannot be written (disk full, read-only
// file, a lock held too long): Log/Record/Flush never throw storage errors. What cannot
// be written stays queued in memory, in order, and is retried at the next event, the
// next full chunk or the next Flush(); status() says what is pending, what was lost
// and why. Memory is bounded: beyond max_pending_samples the oldest telemetry chunks
// are dropped (and counted); events are dropped only beyond max_pending_events.
//
// Thread safety: one thread (the console's storage thread) owns a SessionWriter and
// its Store. Telemetry at 250 Hz costs one vector push per sample and one transaction
// per chunk (1 s by default).
#pragma once

#include <cstdint>
#include <deque>
#include <exotune/storage/store.hpp>
#include <optional>
#include <string>
#include <vector>

namespace exotune::storage {

struct SessionWriterOptions {
  std::size_t chunk_samples = 250;              // samples per stored chunk (1 s at 250 Hz)
  std::size_t max_pending_samples = 250 * 600;  // keep 10 min of telemetry while failing
  std::size_t max_pending_events = 100000;
};

struct SessionWriterStatus {
  bool healthy = true;  // the last write attempt succeeded
  ErrorKind last_error_kind = ErrorKind::kInternal;
  std::string last_error;  // message of the last failure ("" if none yet)
  std::size_t pending_events = 0;
  std::size_t pending_samples = 0;  // queued in memory, not yet in the database
  std::uint64_t stored_events = 0;
  std::uint64_t stored_samples = 0;
  std::uint64_t dropped_events = 0;
  std::uint64_t dropped_samples = 0;
  std::uint64_t failures = 0;  // write attempts that failed
};

class SessionWriter {
 public:
  SessionWriter(Store* store, std::int64_t session_id, double rate_hz,
                SessionWriterOptions options = {});
  ~SessionWriter();  // flushes what it can
  SessionWriter(const SessionWriter&) = delete;
  SessionWriter& operator=(const SessionWriter&) = delete;

  // Store the event now (after anything still queued); true if it is in the database.
  bool Log(const Event& e);
  // Buffer a sample; a full chunk is written at once. Never blocks for long: a busy
  // database is retried at the next chunk.
  void Record(const TelemetrySample& s);
  // Write everything queued, including a partial chunk. True if nothing is pending.
  bool Flush();

  const SessionWriterStatus& status() const { return status_; }
  std::optional<std::int64_t> recording_id() const { return recording_id_; }

 private:
  bool WriteEvents();
  bool WriteChunks();
  void Failed(const StorageError& e);
  void UpdateCounts();

  Store* store_;
  std::int64_t session_id_;
  double rate_hz_;
  SessionWriterOptions opt_;
  std::optional<std::int64_t> recording_id_;
  std::int64_t next_seq_ = 0;
  std::vector<TelemetrySample> current_;
  std::deque<std::vector<TelemetrySample>> chunks_;  // complete, not yet stored
  std::deque<Event> events_;                         // not yet stored
  SessionWriterStatus status_;
};

}  // namespace exotune::storage
