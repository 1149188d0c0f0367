#include <exotune/storage/session_writer.hpp>

namespace exotune::storage {

SessionWriter::SessionWriter(Store* store, std::int64_t session_id, double rate_hz,
                             SessionWriterOptions options)
    : store_(store), session_id_(session_id), rate_hz_(rate_hz), opt_(options) {
  if (opt_.chunk_samples == 0 || opt_.chunk_samples > 65535) opt_.chunk_samples = 250;
  current_.reserve(opt_.chunk_samples);
}

SessionWriter::~SessionWriter() { Flush(); }

void SessionWriter::Failed(const StorageError& e) {
  status_.healthy = false;
  status_.last_error_kind = e.kind();
  status_.last_error = e.what();
  ++status_.failures;
}

void SessionWriter::UpdateCounts() {
  status_.pending_events = events_.size();
  std::size_t n = current_.size();
  for (const auto& c : chunks_) n += c.size();
  status_.pending_samples = n;
}

bool SessionWriter::WriteEvents() {
  if (events_.empty()) return true;
  try {
    // All queued events in one transaction: after an outage they land together.
    std::vector<Event> batch(events_.begin(), events_.end());
    store_->AddEvents(session_id_, batch);
    status_.stored_events += batch.size();
    events_.clear();
    status_.healthy = true;
  } catch (const StorageError& e) {
    Failed(e);
  }
  UpdateCounts();
  return events_.empty();
}

bool SessionWriter::WriteChunks() {
  try {
    while (!chunks_.empty()) {
      if (!recording_id_) recording_id_ = store_->StartRecording(session_id_, rate_hz_);
      store_->AppendChunk(*recording_id_, next_seq_, chunks_.front());
      ++next_seq_;
      status_.stored_samples += chunks_.front().size();
      chunks_.pop_front();
      status_.healthy = true;
    }
  } catch (const StorageError& e) {
    Failed(e);
  }
  // Bound the memory: drop the oldest telemetry first (events are worth more).
  UpdateCounts();
  while (!chunks_.empty() && status_.pending_samples > opt_.max_pending_samples) {
    status_.dropped_samples += chunks_.front().size();
    chunks_.pop_front();
    UpdateCounts();
  }
  return chunks_.empty();
}

bool SessionWriter::Log(const Event& e) {
  if (events_.size() >= opt_.max_pending_events) {
    events_.pop_front();
    ++status_.dropped_events;
  }
  events_.push_back(e);
  return WriteEvents();
}

void SessionWriter::Record(const TelemetrySample& s) {
  current_.push_back(s);
  if (current_.size() < opt_.chunk_samples) {
    ++status_.pending_samples;
    return;
  }
  chunks_.push_back(std::move(current_));
  current_ = {};
  current_.reserve(opt_.chunk_samples);
  if (!events_.empty()) WriteEvents();
  WriteChunks();
}

bool SessionWriter::Flush() {
  if (!current_.empty()) {
    chunks_.push_back(std::move(current_));
    current_ = {};
    current_.reserve(opt_.chunk_samples);
  }
  const bool ev = WriteEvents();
  const bool ch = WriteChunks();
  return ev && ch;
}

}  // namespace exotune::storage
