// Versioned profiles: save (optimistic concurrency), load (validated), list, diff.
#include <algorithm>
#include <exotune/io/param_file.hpp>
#include <exotune/storage/store.hpp>
#include <map>
#include <set>
#include <sstream>

#include "store_impl.hpp"

namespace exotune::storage {
namespace ctl = exotune::controller;

namespace {

std::string DescribeValue(const ctl::ParamSpec& s, double v, ctl::ParamError e) {
  std::ostringstream m;
  m << "'" << s.name << "' = " << v << " " << s.unit << " is " << ctl::ToString(e);
  if (e == ctl::ParamError::kBelowMin || e == ctl::ParamError::kAboveMax) {
    m << " (allowed " << s.min << " .. " << s.max << " " << s.unit << ")";
  }
  return m.str();
}

ProfileMeta ReadMeta(const sql::Stmt& st, std::string_view code) {
  // Columns: id, version, parent_version, author, created_us, feedback_note, schema_hash,
  //          source, active(0/1)
  ProfileMeta m;
  m.id = st.Int(0);
  m.participant_code = std::string(code);
  m.version = static_cast<int>(st.Int(1));
  if (auto p = st.OptInt(2)) m.parent_version = static_cast<int>(*p);
  m.author = st.Text(3);
  m.created_us = st.Int(4);
  m.feedback_note = st.Text(5);
  m.schema_hash = st.Text(6);
  m.source = st.Text(7);
  m.active = st.Int(8) != 0;
  return m;
}

constexpr std::string_view kMetaSelect =
    "SELECT pr.id, pr.version, pr.parent_version, pr.author, pr.created_us, pr.feedback_note, "
    "pr.schema_hash, pr.source, (pa.active_version IS pr.version) FROM profiles pr "
    "JOIN participants pa ON pa.id = pr.participant_id ";

std::optional<ProfileMeta> FindMeta(Store::Impl& s, std::int64_t pid, std::string_view code,
                                    int version) {
  sql::Stmt st(s.db, std::string(kMetaSelect) + "WHERE pr.participant_id = ? AND pr.version = ?");
  st.Bind(1, pid).Bind(2, version);
  if (!st.Step()) return std::nullopt;
  return ReadMeta(st, code);
}

ProfileMeta GetMeta(Store::Impl& s, std::int64_t pid, std::string_view code, int version) {
  auto m = FindMeta(s, pid, code, version);
  if (!m) {
    throw StorageError(ErrorKind::kNotFound, "participant '" + std::string(code) +
                                                 "' has no profile version " +
                                                 std::to_string(version));
  }
  return *m;
}

std::vector<std::pair<std::string, double>> StoredValues(Store::Impl& s, std::int64_t profile_id) {
  auto& st = s.Prepare("SELECT name, value FROM profile_values WHERE profile_id = ?");
  st.Bind(1, profile_id);
  std::vector<std::pair<std::string, double>> out;
  while (st.Step()) out.emplace_back(st.Text(0), st.Real(1));
  st.Reset();
  return out;
}

struct Latest {
  int version;
  std::string author;
  std::int64_t created_us;
};

std::optional<Latest> LatestRow(Store::Impl& s, std::int64_t pid) {
  auto& st = s.Prepare(
      "SELECT version, author, created_us FROM profiles WHERE participant_id = ? "
      "ORDER BY version DESC LIMIT 1");
  st.Bind(1, pid);
  std::optional<Latest> out;
  if (st.Step()) out = Latest{static_cast<int>(st.Int(0)), st.Text(1), st.Int(2)};
  st.Reset();
  return out;
}

}  // namespace

Profile ValidateStoredValues(std::span<const std::pair<std::string, double>> values,
                             std::string_view what) {
  Profile p;
  std::vector<bool> seen(ctl::kParamCount, false);
  for (const auto& [name, value] : values) {
    const auto id = ctl::FindParam(name);
    if (!id) {
      p.unknown_names.push_back(name);
      continue;
    }
    const auto err = ctl::ValidateParam(*id, value);
    if (err != ctl::ParamError::kOk) {
      throw StorageError(
          ErrorKind::kInvalid,
          std::string(what) + ": " + DescribeValue(ctl::Spec(*id), value, err) + "; refusing it");
    }
    p.params[*id] = value;
    seen[static_cast<std::size_t>(*id)] = true;
  }
  for (std::size_t i = 0; i < ctl::kParamCount; ++i) {
    if (!seen[i]) p.defaulted_names.emplace_back(ctl::kParamTable[i].name);
  }
  std::sort(p.unknown_names.begin(), p.unknown_names.end());
  const auto set = ctl::ValidateSet(p.params);
  if (!set.ok()) {
    throw StorageError(ErrorKind::kInvalid,
                       std::string(what) + ": '" + std::string(ctl::Spec(set.id).name) + "' is " +
                           std::string(ctl::ToString(set.error)) + "; refusing it");
  }
  return p;
}

ProfileMeta Store::SaveProfile(const SaveProfileRequest& r) {
  const std::string ctx = "profile for '" + r.participant_code + "' not saved";
  const auto v = ctl::ValidateSet(r.params);
  if (!v.ok()) {
    const auto& s = ctl::Spec(v.id);
    throw StorageError(ErrorKind::kInvalid, ctx + ": " + DescribeValue(s, r.params[v.id], v.error));
  }
  if (r.author.empty()) throw StorageError(ErrorKind::kInvalid, ctx + ": no author given");
  const int version = WithContext(ctx, [&] {
    WriteTxn txn(*impl_, Durability::kFull, "save a profile");
    const auto pid = impl_->ParticipantId(r.participant_code);
    const auto latest = LatestRow(*impl_, pid);
    const std::optional<int> latest_version =
        latest ? std::optional<int>(latest->version) : std::nullopt;
    if (latest_version != r.based_on_version) {
      std::string msg = ctx + ": ";
      if (!latest) {
        msg += "it is based on version " + std::to_string(*r.based_on_version) +
               " but the participant has no profile";
        throw ConflictError(msg, 0, "");
      }
      msg += r.based_on_version
                 ? "it was edited from version " + std::to_string(*r.based_on_version)
                 : std::string("it was made as a first profile");
      msg += ", but version " + std::to_string(latest->version) + " was saved by " +
             latest->author + " at " + FormatTimeUs(latest->created_us) +
             " in the meantime. Reload, compare and save again";
      throw ConflictError(msg, latest->version, latest->author);
    }
    const int next = latest ? latest->version + 1 : 1;
    auto& ins = impl_->Prepare(
        "INSERT INTO profiles (participant_id, version, parent_version, author, created_us, "
        "feedback_note, schema_hash, source) VALUES (?, ?, ?, ?, ?, ?, ?, ?)");
    ins.Bind(1, pid).Bind(2, next).Bind(3, r.based_on_version).Bind(4, r.author);
    ins.Bind(5, impl_->clock_us()).Bind(6, r.feedback_note).Bind(7, io::SchemaHashHex());
    ins.Bind(8, r.source);
    ins.Run();
    const auto profile_id = sqlite3_last_insert_rowid(impl_->db);
    auto& val =
        impl_->Prepare("INSERT INTO profile_values (profile_id, name, value) VALUES (?, ?, ?)");
    for (std::size_t i = 0; i < ctl::kParamCount; ++i) {
      val.Bind(1, profile_id).Bind(2, ctl::kParamTable[i].name).Bind(3, r.params.values[i]);
      val.Run();
    }
    if (r.make_active) {
      auto& act = impl_->Prepare("UPDATE participants SET active_version = ? WHERE id = ?");
      act.Bind(1, next).Bind(2, pid);
      act.Run();
    }
    txn.Commit();
    return next;
  });
  const auto pid = impl_->ParticipantId(r.participant_code);
  return GetMeta(*impl_, pid, r.participant_code, version);
}

Profile Store::LoadProfile(std::string_view code, std::optional<int> version) {
  const auto pid = impl_->ParticipantId(code);
  if (!version) {
    const auto p = GetParticipant(code);
    if (p.active_version) {
      version = p.active_version;
    } else if (auto l = LatestRow(*impl_, pid)) {
      version = l->version;
    } else {
      throw StorageError(ErrorKind::kNotFound,
                         "participant '" + std::string(code) + "' has no profile yet");
    }
  }
  auto meta = GetMeta(*impl_, pid, code, *version);
  const auto values = StoredValues(*impl_, meta.id);
  Profile p = ValidateStoredValues(
      values, "profile of '" + std::string(code) + "' version " + std::to_string(*version));
  p.meta = std::move(meta);
  p.schema_matches = p.meta.schema_hash == io::SchemaHashHex();
  return p;
}

std::vector<ProfileMeta> Store::ListProfiles(std::string_view code) {
  const auto pid = impl_->ParticipantId(code);
  sql::Stmt st(impl_->db,
               std::string(kMetaSelect) + "WHERE pr.participant_id = ? ORDER BY pr.version");
  st.Bind(1, pid);
  std::vector<ProfileMeta> out;
  while (st.Step()) out.push_back(ReadMeta(st, code));
  return out;
}

std::optional<int> Store::LatestVersion(std::string_view code) {
  const auto l = LatestRow(*impl_, impl_->ParticipantId(code));
  if (!l) return std::nullopt;
  return l->version;
}

void Store::SetActiveVersion(std::string_view code, int version) {
  WithContext(
      "cannot make version " + std::to_string(version) + " of '" + std::string(code) + "' active",
      [&] {
        WriteTxn txn(*impl_, Durability::kFull, "set the active profile");
        const auto pid = impl_->ParticipantId(code);
        (void)GetMeta(*impl_, pid, code, version);
        auto& act = impl_->Prepare("UPDATE participants SET active_version = ? WHERE id = ?");
        act.Bind(1, version).Bind(2, pid);
        act.Run();
        txn.Commit();
      });
}

std::vector<ParamChange> Store::DiffProfiles(std::string_view code, int v1, int v2) {
  const auto pid = impl_->ParticipantId(code);
  const auto a = GetMeta(*impl_, pid, code, v1);
  const auto b = GetMeta(*impl_, pid, code, v2);
  std::map<std::string, double> va, vb;
  for (auto& [n, x] : StoredValues(*impl_, a.id)) va[n] = x;
  for (auto& [n, x] : StoredValues(*impl_, b.id)) vb[n] = x;
  auto get = [](const std::map<std::string, double>& m, const std::string& n) {
    const auto it = m.find(n);
    return it == m.end() ? std::optional<double>() : std::optional<double>(it->second);
  };
  std::vector<ParamChange> out;
  for (const auto& spec : ctl::kParamTable) {
    const std::string n(spec.name);
    const auto o = get(va, n), w = get(vb, n);
    if (o != w) out.push_back({n, &spec, o, w});
  }
  std::set<std::string> unknown;
  for (const auto& [n, x] : va) {
    if (!ctl::FindParam(n)) unknown.insert(n);
  }
  for (const auto& [n, x] : vb) {
    if (!ctl::FindParam(n)) unknown.insert(n);
  }
  for (const auto& n : unknown) {
    const auto o = get(va, n), w = get(vb, n);
    if (o != w) out.push_back({n, nullptr, o, w});
  }
  return out;
}

}  // namespace exotune::storage
