// StorageRecordStore: the console's records in the exotune database (the SQLite storage
// library, storage/; issue 6). Participants, immutable profile versions, sessions and
// their events land in one file that `exotune db` reads as well.
//
// Opening (Open) throws storage::StorageError, naming the file and the reason, when the
// file cannot be used: not SQLite, another application's database, corrupt, made by a
// newer exotune, unwritable. The storage library never writes such a file, so the
// console can fall back to MemoryStore and leave the file exactly as it was.
//
// Mapping onto the storage library:
//   - Participants: code, body mass, height (height <= 0 means unknown: not stored).
//   - SaveVersion: a new immutable profile version (author, note = the participant's
//     feedback, every parameter value), made the active one. The storage library keeps
//     one linear chain per participant and refuses a save whose base is no longer the
//     latest version (another console saved in between): the base is the latest version
//     this store has seen (read by Versions() or saved by itself). A refused save throws
//     with the storage library's words (who saved what, when); the next save is based
//     on the newer version. When the console's parent (the version the edit came from,
//     e.g. a revert to v1) is not that base, the stored source says so:
//     "console:from-vN".
//   - Sessions: kind (acclimation / refinement), participant, device id, this build's
//     version, the active profile version at the start, start and end times.
//   - Events, by console kind (the storage kinds are in storage/events.hpp):
//       loa      with detail.loa   -> loa_change (requested = accepted = the request; the
//                                     device's own clamping shows in its status)
//       apply, revert with detail.apply -> param_apply (request id, version, changes)
//       ack      with detail.ack   -> param_ack (accepted / rejected / timeout, reason,
//                                     latency)
//       feedback                   -> feedback (the participant's words, the version)
//       fault    with detail.fault -> fault (code, text) or fault_cleared (by "device")
//       estop    with detail.estop -> estop (console or device)
//       everything else (session, participant, device, profile, draft, export, sim,
//       note, and the kinds above without their detail)
//                                  -> note, text "[kind] text", so the console kind
//                                     is kept and read back
//     Events() reads them back with the console kind; typed events whose storage type
//     has no free text (loa_change, param_apply, estop) read back with the storage
//     library's description of them ("LoA target 0.40 at 0.050/s") as their text.
//     Events go through a storage::SessionWriter: one that cannot be written (disk
//     full, a lock held too long) stays queued in memory and is written with the next
//     one; AddEvent then throws to say the records are behind, with the reason.
//   - Times: the database holds wall-clock microseconds (the storage library's clock);
//     the console's t_s is device time. The store anchors the two when it opens and
//     again at each StartSession (wall = anchor_wall + (t_s - anchor_t) s), and reads
//     back through the same anchor, so records of this run read back as they were given
//     and older ones as negative seconds (before the anchor).
//   - ExportSession: the storage library's CSV export (session, events, telemetry) into
//     export_dir (default: "exports" next to the database file).
//
// Thread safety: one thread (the console's UI thread) uses a StorageRecordStore.
#pragma once

#include <cstdint>
#include <exotune/storage/session_writer.hpp>
#include <exotune/storage/store.hpp>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "record_store.hpp"

namespace exotune::console {

struct StorageStoreOptions {
  std::string export_dir;            // "" = DIR_OF_DATABASE/exports
  std::string author = "clinician";  // used when a VersionRecord has no author
  storage::OpenOptions open;         // e.g. a clock for tests
  std::string software_version;      // "" = this build's version
};

class StorageRecordStore final : public RecordStore {
 public:
  // Open (creating if needed) the database at `path`. Throws storage::StorageError.
  static std::unique_ptr<StorageRecordStore> Open(const std::string& path,
                                                  StorageStoreOptions options = {});
  ~StorageRecordStore() override;  // flushes and ends nothing: open sessions stay open
  // Not copyable or movable: the session writers point at store_.
  StorageRecordStore(const StorageRecordStore&) = delete;
  StorageRecordStore& operator=(const StorageRecordStore&) = delete;

  std::string Describe() const override;  // "SQLite database PATH"
  std::vector<ParticipantRecord> Participants() override;
  void CreateParticipant(const ParticipantRecord& p) override;
  std::vector<VersionRecord> Versions(const std::string& code) override;
  int SaveVersion(const std::string& code, const VersionRecord& v) override;
  int StartSession(const std::string& code, double t_s, const SessionStart& start) override;
  void EndSession(int session, double t_s) override;
  void AddEvent(int session, const EventRecord& e) override;
  // Recorded in chunks of 1 s through the session's SessionWriter; times on the same
  // wall-clock anchor as the events, so an export lines them up.
  void AddTelemetry(int session, const std::vector<ui::TelemetrySample>& samples,
                    controller::Fault fault) override;
  std::vector<EventRecord> Events(int session) override;
  std::vector<SessionRecord> Sessions(const std::string& code) override;
  ExportResult ExportSession(int session) override;

  const std::string& path() const { return store_.path(); }
  const std::string& export_dir() const { return export_dir_; }
  storage::Store& store() { return store_; }

  // The storage event a console event becomes, and the console event it reads back as
  // (see the mapping above). Exposed for tests.
  static storage::EventData ToStorage(const EventRecord& e);
  static EventRecord FromStorage(const storage::EventData& d);

 private:
  StorageRecordStore(storage::Store store, StorageStoreOptions options);
  std::int64_t WallUs(double t_s) const;
  double ConsoleS(std::int64_t wall_us) const;
  storage::SessionWriter& Writer(int session);

  storage::Store store_;
  StorageStoreOptions opt_;
  std::string export_dir_;
  std::int64_t anchor_wall_us_ = 0;
  double anchor_t_s_ = 0.0;
  std::map<std::string, int> latest_seen_;  // participant -> latest version seen
  std::map<int, std::unique_ptr<storage::SessionWriter>> writers_;  // open sessions
};

}  // namespace exotune::console
