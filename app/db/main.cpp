// exotune-db: the study coordinator's command line over the exotune database.
//
//   exotune db [--db FILE] participants
//   exotune db [--db FILE] profiles CODE
//   exotune db [--db FILE] diff CODE V1 V2
//   exotune db [--db FILE] export-session ID --csv DIR
//   exotune db [--db FILE] export-profile CODE [--version V] [-o FILE]
//   exotune db [--db FILE] import-profile CODE FILE [--author A] [--note N] [--based-on V]
//   exotune db [--db FILE] check
// and, to set a study up: add-participant CODE --mass KG [--height M] [--notes TEXT],
// sessions [CODE].
//
// Exit codes: 0 done; 1 error (message on stderr); 2 usage; 3 check found problems (or
// the file was refused as corrupt or foreign); 4 a conflicting save was refused.
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exotune/storage/export.hpp>
#include <exotune/storage/store.hpp>
#include <iostream>
#include <string>

namespace {

namespace st = exotune::storage;
namespace ctl = exotune::controller;

std::string TimeUtc(std::int64_t t_us) {
  const std::time_t t = static_cast<std::time_t>(t_us / 1000000);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M:%S", &tm);
  return buf;
}

std::string DefaultAuthor() {
  if (const char* u = std::getenv("USER"); u && *u) return u;
  return "exotune-db";
}

// A value in the unit people read, e.g. "2.9 deg" for 0.05 rad.
std::string Display(const ctl::ParamSpec* s, std::optional<double> v) {
  if (!v) return "(not stored)";
  char buf[64];
  if (!s) {
    std::snprintf(buf, sizeof buf, "%g", *v);
    return buf;
  }
  std::snprintf(buf, sizeof buf, "%.*f", s->decimals + 1, *v * s->display_scale);
  return buf;
}

st::Store OpenExisting(const std::string& path) {
  st::OpenOptions o;
  o.create = false;
  return st::Store::Open(path, o);
}

int Participants(const std::string& db) {
  auto s = OpenExisting(db);
  const auto list = s.ListParticipants();
  std::printf("%-12s %8s %7s %9s %7s %9s  %s\n", "code", "mass_kg", "height", "versions", "active",
              "sessions", "notes");
  for (const auto& p : list) {
    std::printf("%-12s %8.1f %7s %9d %7s %9d  %s\n", p.code.c_str(), p.body_mass_kg,
                p.height_m ? (std::to_string(*p.height_m).substr(0, 4) + "m").c_str() : "-",
                p.version_count, p.active_version ? std::to_string(*p.active_version).c_str() : "-",
                p.session_count, p.notes.c_str());
  }
  std::printf("%zu participant(s) in %s\n", list.size(), s.path().c_str());
  return 0;
}

int AddParticipant(const std::string& db, const st::NewParticipant& np) {
  auto s = st::Store::Open(db);
  const auto p = s.AddParticipant(np);
  std::printf("added participant %s (%.1f kg) to %s\n", p.code.c_str(), p.body_mass_kg,
              s.path().c_str());
  return 0;
}

int Profiles(const std::string& db, const std::string& code) {
  auto s = OpenExisting(db);
  const auto p = s.GetParticipant(code);
  const auto list = s.ListProfiles(code);
  std::printf("%s (%.1f kg): %zu version(s), active %s\n", p.code.c_str(), p.body_mass_kg,
              list.size(), p.active_version ? std::to_string(*p.active_version).c_str() : "none");
  std::printf("  %4s %6s  %-19s  %-12s %-22s %s\n", "ver", "parent", "saved (UTC)", "author",
              "source", "feedback");
  for (const auto& m : list) {
    std::printf("%c %4d %6s  %-19s  %-12s %-22s %s\n", m.active ? '*' : ' ', m.version,
                m.parent_version ? std::to_string(*m.parent_version).c_str() : "-",
                TimeUtc(m.created_us).c_str(), m.author.c_str(), m.source.c_str(),
                m.feedback_note.c_str());
  }
  return 0;
}

int Diff(const std::string& db, const std::string& code, int v1, int v2) {
  auto s = OpenExisting(db);
  const auto changes = s.DiffProfiles(code, v1, v2);
  std::printf("%s: version %d -> %d, %zu parameter(s) changed\n", code.c_str(), v1, v2,
              changes.size());
  for (const auto& c : changes) {
    if (c.spec) {
      std::printf("  %-28s %10s -> %-10s %s", c.name.c_str(), Display(c.spec, c.old_value).c_str(),
                  Display(c.spec, c.new_value).c_str(), std::string(c.spec->display_unit).c_str());
      if (c.spec->display_scale != 1.0 && c.old_value && c.new_value) {
        std::printf("   (%g -> %g %s)", *c.old_value, *c.new_value,
                    std::string(c.spec->unit).c_str());
      }
      std::printf("\n");
    } else {
      std::printf("  %-28s %10s -> %-10s (not in this build's parameter table)\n", c.name.c_str(),
                  Display(nullptr, c.old_value).c_str(), Display(nullptr, c.new_value).c_str());
    }
  }
  return 0;
}

int Sessions(const std::string& db, const std::string& code) {
  auto s = OpenExisting(db);
  const auto list = code.empty() ? s.ListSessions() : s.ListSessions(code);
  std::printf("%6s %-10s %-12s %-12s %8s  %-19s  %-19s %7s %10s\n", "id", "code", "kind", "device",
              "profile", "started (UTC)", "ended (UTC)", "events", "samples");
  for (const auto& x : list) {
    std::int64_t samples = 0;
    for (const auto& r : s.ListRecordings(x.id)) samples += r.sample_count;
    std::printf("%6lld %-10s %-12s %-12s %8s  %-19s  %-19s %7d %10lld\n",
                static_cast<long long>(x.id), x.participant_code.c_str(),
                std::string(st::ToString(x.kind)).c_str(), x.device_id.c_str(),
                x.profile_version ? ("v" + std::to_string(*x.profile_version)).c_str() : "-",
                TimeUtc(x.started_us).c_str(), x.ended_us ? TimeUtc(*x.ended_us).c_str() : "-",
                x.event_count, static_cast<long long>(samples));
  }
  return 0;
}

int ExportSession(const std::string& db, std::int64_t id, const std::string& dir) {
  auto s = OpenExisting(db);
  const auto e = st::ExportSessionCsv(s, id, dir);
  std::printf("session %lld: %zu event(s), %zu telemetry sample(s)\n  %s\n  %s\n  %s\n",
              static_cast<long long>(id), e.events, e.samples, e.session_csv.c_str(),
              e.events_csv.c_str(), e.telemetry_csv.c_str());
  return 0;
}

void WarnNames(const char* what, const std::vector<std::string>& unknown,
               const std::vector<std::string>& defaulted) {
  for (const auto& n : unknown) {
    std::fprintf(stderr, "warning: %s: unknown parameter '%s' ignored\n", what, n.c_str());
  }
  if (defaulted.empty()) return;
  std::string names;
  for (std::size_t i = 0; i < defaulted.size() && i < 6; ++i)
    names += (i ? ", " : "") + defaulted[i];
  if (defaulted.size() > 6) names += ", ...";
  std::fprintf(stderr, "warning: %s: %zu parameter(s) missing, the table defaults are used (%s)\n",
               what, defaulted.size(), names.c_str());
}

int ExportProfile(const std::string& db, const std::string& code, std::optional<int> version,
                  const std::string& out) {
  auto s = OpenExisting(db);
  const auto p = s.LoadProfile(code, version);
  WarnNames("stored profile", p.unknown_names, p.defaulted_names);
  const auto text = st::ProfileToJsonText(p);
  if (out.empty() || out == "-") {
    std::fwrite(text.data(), 1, text.size(), stdout);
  } else {
    st::WriteFileAtomically(out, text);
    std::fprintf(stderr, "%s version %d written to %s\n", code.c_str(), p.meta.version,
                 out.c_str());
  }
  return 0;
}

int ImportProfile(const std::string& db, const st::ImportRequest& r) {
  auto s = OpenExisting(db);
  const auto res = st::ImportProfile(s, r);
  WarnNames(r.file.c_str(), res.unknown_names, res.defaulted_names);
  if (!res.schema_matches) {
    std::fprintf(stderr,
                 res.file_schema_hash.empty()
                     ? "warning: %s has no schema_hash; values were matched by name\n"
                     : "warning: %s was written for another parameter table (schema hash "
                       "differs); values were matched by name\n",
                 r.file.c_str());
  }
  std::printf("%s: saved version %d%s from %s%s\n", r.participant_code.c_str(), res.meta.version,
              res.meta.parent_version
                  ? (" (based on " + std::to_string(*res.meta.parent_version) + ")").c_str()
                  : "",
              r.file.c_str(), res.meta.active ? ", now active" : "");
  return 0;
}

int Check(const std::string& db) {
  st::OpenOptions o;
  o.create = false;
  o.check = st::IntegrityCheck::kFull;
  st::Store s = [&] {
    try {
      return st::Store::Open(db, o);
    } catch (const st::StorageError& e) {
      if (e.kind() == st::ErrorKind::kCorrupt || e.kind() == st::ErrorKind::kForeign ||
          e.kind() == st::ErrorKind::kNotADatabase || e.kind() == st::ErrorKind::kTooNew) {
        std::printf("FAILED: %s\n", e.what());
        std::exit(3);
      }
      throw;
    }
  }();
  const auto r = s.Check(st::IntegrityCheck::kFull);
  std::printf("database:        %s\n", s.path().c_str());
  std::printf("schema version:  %d (this build: %d)\n", r.schema_version, r.supported_version);
  std::printf("journal mode:    %s%s\n", r.journal_mode.c_str(),
              s.read_only() ? " (read-only)" : "");
  std::printf("size:            %lld pages of %lld bytes (%lld free)\n",
              static_cast<long long>(r.page_count), static_cast<long long>(r.page_size),
              static_cast<long long>(r.freelist_count));
  std::printf("integrity:       %s\n", r.ok ? "ok" : "FAILED");
  for (const auto& p : r.problems) std::printf("  %s\n", p.c_str());
  return r.ok ? 0 : 3;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"exotune-db: participants, profiles and sessions in the exotune database"};
  app.require_subcommand(1);
  app.fallthrough();
  std::string db = st::DefaultDbPath();
  app.add_option("--db", db, "database file")->capture_default_str();

  auto* participants = app.add_subcommand("participants", "list participants");

  st::NewParticipant np;
  auto* add = app.add_subcommand("add-participant", "add a participant (de-identified code)");
  add->add_option("CODE", np.code, "study code, e.g. P007")->required();
  add->add_option("--mass", np.body_mass_kg, "body mass [kg]")->required();
  double height = 0.0;
  auto* height_opt = add->add_option("--height", height, "height [m]");
  add->add_option("--notes", np.notes, "free text (no names)");

  std::string code;
  auto* profiles = app.add_subcommand("profiles", "list a participant's profile versions");
  profiles->add_option("CODE", code)->required();

  int v1 = 0, v2 = 0;
  auto* diff = app.add_subcommand("diff", "what changed between two profile versions");
  diff->add_option("CODE", code)->required();
  diff->add_option("V1", v1)->required();
  diff->add_option("V2", v2)->required();

  std::string sessions_code;
  auto* sessions = app.add_subcommand("sessions", "list sessions (of one participant)");
  sessions->add_option("CODE", sessions_code);

  std::int64_t session_id = 0;
  std::string csv_dir;
  auto* export_session =
      app.add_subcommand("export-session", "a session's events and telemetry to CSV");
  export_session->add_option("ID", session_id)->required();
  export_session->add_option("--csv", csv_dir, "output folder")->required();

  int version = 0;
  std::string out;
  auto* export_profile = app.add_subcommand("export-profile", "a profile as a JSON parameter file");
  export_profile->add_option("CODE", code)->required();
  auto* version_opt = export_profile->add_option("--version", version, "default: the active one");
  export_profile->add_option("-o,--output", out, "file (default: standard output)");

  st::ImportRequest imp;
  imp.author = DefaultAuthor();
  int based_on = 0;
  auto* import_profile =
      app.add_subcommand("import-profile", "save a JSON parameter file as a new version");
  import_profile->add_option("CODE", imp.participant_code)->required();
  import_profile->add_option("FILE", imp.file)->required()->check(CLI::ExistingFile);
  import_profile->add_option("--author", imp.author)->capture_default_str();
  import_profile->add_option("--note", imp.feedback_note, "feedback note saved with the version");
  auto* based_opt = import_profile->add_option(
      "--based-on", based_on, "refuse the import unless this is still the latest version");
  bool no_activate = false;
  import_profile->add_flag("--no-activate", no_activate, "keep the active version as it is");

  auto* check = app.add_subcommand("check", "integrity check and schema version");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help and --version print and exit 0; every other parse error is a usage error,
    // exit 2 as documented (CLI11's own codes, 104-114, would collide with nothing but
    // tell a script nothing either).
    const int printed = app.exit(e);
    return printed == 0 ? 0 : 2;
  }

  try {
    if (*participants) return Participants(db);
    if (*add) {
      if (*height_opt) np.height_m = height;
      return AddParticipant(db, np);
    }
    if (*profiles) return Profiles(db, code);
    if (*diff) return Diff(db, code, v1, v2);
    if (*sessions) return Sessions(db, sessions_code);
    if (*export_session) return ExportSession(db, session_id, csv_dir);
    if (*export_profile) {
      return ExportProfile(db, code, *version_opt ? std::optional<int>(version) : std::nullopt,
                           out);
    }
    if (*import_profile) {
      if (*based_opt) {
        imp.based_on_latest = false;
        imp.based_on_version = based_on;
      }
      imp.make_active = !no_activate;
      return ImportProfile(db, imp);
    }
    if (*check) return Check(db);
  } catch (const st::ConflictError& e) {
    std::fprintf(stderr, "exotune-db: conflict: %s\n", e.what());
    return 4;
  } catch (const st::StorageError& e) {
    std::fprintf(stderr, "exotune-db: error: %s\n", e.what());
    const auto k = e.kind();
    return (k == st::ErrorKind::kCorrupt || k == st::ErrorKind::kForeign ||
            k == st::ErrorKind::kNotADatabase)
               ? 3
               : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "exotune-db: error: %s\n", e.what());
    return 1;
  }
  return 2;
}
