// Where the console keeps participants, profile versions, sessions and events.
//
// One interface, two stores: StorageRecordStore (storage_record_store.hpp) keeps the
// records in the SQLite database of the storage library (issue 6); MemoryStore keeps
// everything for the life of the process and says so in the UI ("in memory: not
// saved"), for --memory and as the fallback when the database cannot be opened.
// Methods may throw std::runtime_error (a database that cannot be written); the
// console catches, keeps the session in memory and says so.
//
// Times (t_s) are the console's clock (device time, seconds); a store that keeps wall
// clock times converts, see StorageRecordStore.
//
// Thread safety: none; the console calls a store from its UI thread only.
#pragma once

#include <cstdint>
#include <exotune/controller/fault.hpp>
#include <exotune/controller/params.hpp>
#include <exotune/ui/model.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace exotune::console {

struct ParticipantRecord {
  std::string code;
  double body_mass_kg = 70.0;
  double height_m = 1.70;
};

struct VersionRecord {
  int version = 0;
  int parent = 0;
  double t_s = 0.0;
  std::string author, note;
  controller::ParamSet params;
  bool active = false;  // the participant's active version (the newest, unless chosen)
};

enum class SessionKind : std::uint8_t { kAcclimation, kRefinement };

struct SessionStart {
  SessionKind kind = SessionKind::kAcclimation;
  std::string device_id;  // the device selected when the session started ("" if none)
};

// Typed detail of an event, filled where the console knows it, so that a store with a
// typed event vocabulary (the storage library's) can keep the event typed. A store
// that keeps only text ignores it; an event without detail is kept as text.
struct EventDetail {
  struct Loa {  // "loa" from a LoA request: what was asked
    double target = 0.0;
    double rate_per_s = 0.0;
  };
  struct Change {
    std::string name;                         // parameter table name
    double old_value = 0.0, new_value = 0.0;  // SI
  };
  struct Apply {  // "apply" / "revert": a parameter set sent to the device
    std::uint64_t request_id = 0;
    int version = 0;  // the version it will be saved as when accepted
    std::vector<Change> changes;
  };
  enum class AckResult : std::uint8_t { kAccepted, kRejected, kTimeout };
  struct Ack {  // "ack" of an apply
    std::uint64_t request_id = 0;
    AckResult result = AckResult::kAccepted;
    std::string reason;  // the device's reason for a refusal
    double latency_s = 0.0;
  };
  struct Fault {             // "fault" raised (code != 0) or cleared (cleared = true)
    std::uint16_t code = 0;  // controller::Fault
    bool cleared = false;
  };
  enum class EstopSource : std::uint8_t { kConsole, kDevice };

  std::optional<Loa> loa;
  std::optional<Apply> apply;
  std::optional<Ack> ack;
  std::optional<Fault> fault;
  std::optional<EstopSource> estop;
  std::optional<int> profile_version;  // "feedback": the version it led to, if known
};

struct EventRecord {
  double t_s = 0.0;
  std::string kind;  // "loa", "apply", "ack", "feedback", "fault", "estop", "note", ...
  std::string text;
  EventDetail detail;  // optional typed detail (see above)
};

// What an export wrote.
struct ExportResult {
  std::string dir;
  std::vector<std::string> files;
  std::size_t events = 0, samples = 0;
};

struct SessionRecord {
  int id = 0;
  std::string label;   // start (local time or session clock), kind, event count
  double start_s = 0;  // on the events' clock (Events() t_s)
};

class RecordStore {
 public:
  virtual ~RecordStore() = default;
  virtual std::string Describe() const = 0;  // shown in the participant panel
  // Non-empty: records are not being kept as the user asked, and why (shown in red).
  virtual std::string Problem() const { return {}; }
  virtual std::vector<ParticipantRecord> Participants() = 0;
  virtual void CreateParticipant(const ParticipantRecord& p) = 0;  // throws on a duplicate
  virtual std::vector<VersionRecord> Versions(const std::string& code) = 0;
  // Save a new version (parent = the version it was derived from); returns its number.
  virtual int SaveVersion(const std::string& code, const VersionRecord& v) = 0;
  virtual int StartSession(const std::string& code, double t_s,
                           const SessionStart& start) = 0;  // session id
  virtual void EndSession(int session, double t_s) = 0;
  virtual void AddEvent(int session, const EventRecord& e) = 0;
  virtual std::vector<EventRecord> Events(int session) = 0;
  // The participant's sessions, newest first.
  virtual std::vector<SessionRecord> Sessions(const std::string& code) = 0;
  // The session's telemetry as it arrives (every tick, both sides), with the fault
  // latched at the time. The memory store keeps none (the live traces hold 2 minutes).
  virtual void AddTelemetry(int session, const std::vector<ui::TelemetrySample>& samples,
                            controller::Fault fault) {
    (void)session;
    (void)samples;
    (void)fault;
  }
  // Export a session's events (and telemetry, if any) for analysis. Throws
  // std::runtime_error when the store cannot (the memory store has nothing on disk).
  virtual ExportResult ExportSession(int session) {
    (void)session;
    throw std::runtime_error("records are in memory only: nothing to export");
  }
};

class MemoryStore final : public RecordStore {
 public:
  MemoryStore() = default;
  // The fallback when the database could not be used: `why` says what went wrong.
  explicit MemoryStore(std::string why) : why_(std::move(why)) {}
  std::string Describe() const override {
    return why_.empty() ? "in memory only, not saved to disk" : "in memory: not saved";
  }
  std::string Problem() const override {
    return why_.empty() ? std::string() : "In memory: not saved. " + why_;
  }
  std::vector<ParticipantRecord> Participants() override { return participants_; }
  void CreateParticipant(const ParticipantRecord& p) override;
  std::vector<VersionRecord> Versions(const std::string& code) override;
  int SaveVersion(const std::string& code, const VersionRecord& v) override;
  int StartSession(const std::string& code, double t_s, const SessionStart& start) override;
  void EndSession(int session, double t_s) override;
  void AddEvent(int session, const EventRecord& e) override;
  std::vector<EventRecord> Events(int session) override;
  std::vector<SessionRecord> Sessions(const std::string& code) override;

 private:
  std::string why_;
  std::vector<ParticipantRecord> participants_;
  struct Versions_ {
    std::string code;
    std::vector<VersionRecord> list;
  };
  std::vector<Versions_> versions_;
  struct Session {
    std::string code;
    SessionStart start;
    double start_s = 0, end_s = -1;
    std::vector<EventRecord> events;
  };
  std::vector<Session> sessions_;
};

}  // namespace exotune::console
