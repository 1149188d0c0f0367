// Where the console keeps participants, profile versions, sessions and events.
//
// One interface so the SQLite storage library (issue 6, storage/) can be plugged in: an
// adapter over exotune::storage implements RecordStore and the console does not change.
// Until then MemoryStore keeps everything for the life of the process and says so in
// the UI ("in memory: not saved"). Methods may throw std::runtime_error (a database that
// cannot be written); the console catches, keeps the session in memory and says so.
#pragma once

#include <exotune/controller/params.hpp>
#include <string>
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
};

struct EventRecord {
  double t_s = 0.0;
  std::string kind;  // "loa", "apply", "ack", "feedback", "fault", "estop", "note", ...
  std::string text;
};

class RecordStore {
 public:
  virtual ~RecordStore() = default;
  virtual std::string Describe() const = 0;  // shown in the participant panel
  virtual std::vector<ParticipantRecord> Participants() = 0;
  virtual void CreateParticipant(const ParticipantRecord& p) = 0;  // throws on a duplicate
  virtual std::vector<VersionRecord> Versions(const std::string& code) = 0;
  // Save a new version (parent = the version it was derived from); returns its number.
  virtual int SaveVersion(const std::string& code, const VersionRecord& v) = 0;
  virtual int StartSession(const std::string& code, double t_s) = 0;  // session id
  virtual void EndSession(int session, double t_s) = 0;
  virtual void AddEvent(int session, const EventRecord& e) = 0;
  virtual std::vector<EventRecord> Events(int session) = 0;
};

class MemoryStore final : public RecordStore {
 public:
  std::string Describe() const override { return "in memory only, not saved to disk"; }
  std::vector<ParticipantRecord> Participants() override { return participants_; }
  void CreateParticipant(const ParticipantRecord& p) override;
  std::vector<VersionRecord> Versions(const std::string& code) override;
  int SaveVersion(const std::string& code, const VersionRecord& v) override;
  int StartSession(const std::string& code, double t_s) override;
  void EndSession(int session, double t_s) override;
  void AddEvent(int session, const EventRecord& e) override;
  std::vector<EventRecord> Events(int session) override;

 private:
  std::vector<ParticipantRecord> participants_;
  struct Versions_ {
    std::string code;
    std::vector<VersionRecord> list;
  };
  std::vector<Versions_> versions_;
  struct Session {
    std::string code;
    double start_s = 0, end_s = -1;
    std::vector<EventRecord> events;
  };
  std::vector<Session> sessions_;
};

}  // namespace exotune::console
