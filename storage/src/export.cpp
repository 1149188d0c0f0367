// CSV export of sessions; JSON export/import of profiles.
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <exotune/io/param_file.hpp>
#include <exotune/storage/export.hpp>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "store_impl.hpp"

namespace exotune::storage {
namespace {

// A file written under a temporary name and renamed into place when complete.
class AtomicFile {
 public:
  explicit AtomicFile(std::string path)
      : path_(std::move(path)), tmp_(path_ + ".tmp." + std::to_string(::getpid())) {
    f_ = std::fopen(tmp_.c_str(), "wb");
    if (!f_) {
      throw StorageError(ErrorKind::kIo, "cannot create '" + tmp_ + "': " + std::strerror(errno));
    }
    std::setvbuf(f_, nullptr, _IOFBF, 1 << 16);
  }
  ~AtomicFile() {
    if (f_) {
      std::fclose(f_);
      std::remove(tmp_.c_str());
    }
  }
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  void Write(std::string_view s) {
    if (std::fwrite(s.data(), 1, s.size(), f_) != s.size()) Fail("write");
  }
  std::FILE* file() { return f_; }
  void Commit() {
    if (std::fflush(f_) != 0 || ::fsync(::fileno(f_)) != 0) Fail("flush");
    const int rc = std::fclose(f_);
    f_ = nullptr;
    if (rc != 0) Fail("close");
    if (std::rename(tmp_.c_str(), path_.c_str()) != 0) Fail("rename");
  }

 private:
  [[noreturn]] void Fail(const char* what) {
    const int e = errno;
    throw StorageError(e == ENOSPC ? ErrorKind::kDiskFull : ErrorKind::kIo,
                       std::string("cannot ") + what + " '" + path_ + "': " + std::strerror(e));
  }
  std::string path_, tmp_;
  std::FILE* f_ = nullptr;
};

std::string CsvField(std::string_view s) {
  if (s.find_first_of(",\"\n\r") == std::string_view::npos) return std::string(s);
  std::string out = "\"";
  for (char c : s) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

void PutNum(std::FILE* f, float v) {
  if (std::isnan(v)) {
    std::fputs(",", f);
  } else {
    std::fprintf(f, ",%.7g", static_cast<double>(v));
  }
}

}  // namespace

void WriteFileAtomically(const std::string& path, const std::string& text) {
  AtomicFile f(path);
  f.Write(text);
  f.Commit();
}

SessionExport ExportSessionCsv(Store& store, std::int64_t session_id, const std::string& dir) {
  return WithContext("cannot export session " + std::to_string(session_id), [&] {
    const Session s = store.GetSession(session_id);
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec) throw StorageError(ErrorKind::kIo, "cannot create '" + dir + "': " + ec.message());
    const std::string base =
        (std::filesystem::path(dir) / ("session-" + std::to_string(s.id))).string();
    SessionExport out;
    out.session_csv = base + ".csv";
    out.events_csv = base + "-events.csv";
    out.telemetry_csv = base + "-telemetry.csv";

    {
      std::ostringstream m;
      m << "key,value\n";
      m << "session_id," << s.id << "\n";
      m << "participant," << CsvField(s.participant_code) << "\n";
      m << "kind," << ToString(s.kind) << "\n";
      m << "device_id," << CsvField(s.device_id) << "\n";
      m << "software_version," << CsvField(s.software_version) << "\n";
      m << "profile_version," << (s.profile_version ? std::to_string(*s.profile_version) : "")
        << "\n";
      m << "started_us," << s.started_us << "\n";
      m << "started_utc," << FormatTimeUs(s.started_us) << "\n";
      m << "ended_us," << (s.ended_us ? std::to_string(*s.ended_us) : "") << "\n";
      m << "ended_utc," << (s.ended_us ? FormatTimeUs(*s.ended_us) : "") << "\n";
      WriteFileAtomically(out.session_csv, m.str());
    }
    {
      AtomicFile f(out.events_csv);
      f.Write("event_id,t_us,time_utc,kind,description,data\n");
      for (const auto& e : store.ListEvents(session_id)) {
        f.Write(std::to_string(e.id) + "," + std::to_string(e.event.t_us) + "," +
                FormatTimeUs(e.event.t_us) + "," + std::string(KindName(e.event.data)) + "," +
                CsvField(Describe(e.event.data)) + "," + CsvField(EventDataToJson(e.event.data)) +
                "\n");
        ++out.events;
      }
      f.Commit();
    }
    {
      AtomicFile f(out.telemetry_csv);
      std::string header = "recording_id,t_us,t_s";
      for (auto n : kChannelNames) header += "," + std::string(n);
      header += ",fault,heel_strike_left,heel_strike_right\n";
      f.Write(header);
      std::FILE* fp = f.file();
      for (const auto& rec : store.ListRecordings(session_id)) {
        std::optional<std::int64_t> t0;
        store.ReadRecording(rec.id, [&](std::span<const TelemetrySample> chunk) {
          for (const auto& x : chunk) {
            if (!t0) t0 = x.t_us;
            std::fprintf(fp, "%lld,%lld,%.6f", static_cast<long long>(rec.id),
                         static_cast<long long>(x.t_us), static_cast<double>(x.t_us - *t0) * 1e-6);
            for (const auto& sd : x.side) {
              PutNum(fp, sd.hip_rad);
              PutNum(fp, sd.hip_vel_rad_s);
              PutNum(fp, sd.tau_cmd_Nm);
              PutNum(fp, sd.tau_meas_Nm);
              PutNum(fp, sd.power_W);
              PutNum(fp, sd.alpha);
            }
            PutNum(fp, x.beta);
            PutNum(fp, x.loa);
            std::fprintf(fp, ",%u,%d,%d\n", static_cast<unsigned>(x.fault),
                         (x.heel_strike & kHeelStrikeLeft) ? 1 : 0,
                         (x.heel_strike & kHeelStrikeRight) ? 1 : 0);
            ++out.samples;
          }
        });
      }
      if (std::ferror(fp))
        throw StorageError(ErrorKind::kIo, "cannot write '" + out.telemetry_csv + "'");
      f.Commit();
    }
    return out;
  });
}

std::string ProfileToJsonText(const Profile& p) {
  nlohmann::json prov;
  prov["participant"] = p.meta.participant_code;
  prov["version"] = p.meta.version;
  prov["parent_version"] =
      p.meta.parent_version ? nlohmann::json(*p.meta.parent_version) : nlohmann::json(nullptr);
  prov["author"] = p.meta.author;
  prov["created_utc"] = FormatTimeUs(p.meta.created_us);
  prov["created_us"] = p.meta.created_us;
  prov["feedback_note"] = p.meta.feedback_note;
  prov["source"] = p.meta.source;
  prov["saved_schema_hash"] = p.meta.schema_hash;
  if (!p.defaulted_names.empty()) prov["defaulted"] = p.defaulted_names;
  if (!p.unknown_names.empty()) prov["ignored_unknown"] = p.unknown_names;
  return io::ParamsToJson(p.params, prov).dump(2) + "\n";
}

Profile ParseProfileJson(const std::string& text, const std::string& what) {
  nlohmann::json doc;
  try {
    doc = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw StorageError(ErrorKind::kInvalid, what + " is not valid JSON: " + e.what());
  }
  if (!doc.is_object() || !doc.contains("params") || !doc["params"].is_object()) {
    throw StorageError(ErrorKind::kInvalid, what + " has no \"params\" object");
  }
  std::vector<std::pair<std::string, double>> values;
  for (const auto& [name, v] : doc["params"].items()) {
    if (!v.is_number()) {
      throw StorageError(ErrorKind::kInvalid,
                         what + ": '" + name + "' is not a number: " + v.dump());
    }
    values.emplace_back(name, v.get<double>());
  }
  Profile p = ValidateStoredValues(values, what);
  p.schema_matches = doc.contains("schema_hash") && doc["schema_hash"].is_string() &&
                     doc["schema_hash"].get<std::string>() == io::SchemaHashHex();
  if (doc.contains("schema_hash") && doc["schema_hash"].is_string()) {
    p.meta.schema_hash = doc["schema_hash"].get<std::string>();
  }
  return p;
}

ImportResult ImportProfile(Store& store, const ImportRequest& r) {
  std::ifstream in(r.file, std::ios::binary);
  if (!in) throw StorageError(ErrorKind::kIo, "cannot open '" + r.file + "'");
  std::stringstream ss;
  ss << in.rdbuf();
  const Profile p = ParseProfileJson(ss.str(), "'" + r.file + "'");
  SaveProfileRequest s;
  s.participant_code = r.participant_code;
  s.params = p.params;
  s.based_on_version =
      r.based_on_latest ? store.LatestVersion(r.participant_code) : r.based_on_version;
  s.author = r.author;
  s.feedback_note = r.feedback_note.empty()
                        ? "imported from " + std::filesystem::path(r.file).filename().string()
                        : r.feedback_note;
  s.source = "import:" + std::filesystem::path(r.file).filename().string();
  s.make_active = r.make_active;
  ImportResult out;
  out.meta = store.SaveProfile(s);
  out.unknown_names = p.unknown_names;
  out.defaulted_names = p.defaulted_names;
  out.schema_matches = p.schema_matches;
  out.file_schema_hash = p.meta.schema_hash;
  return out;
}

}  // namespace exotune::storage
