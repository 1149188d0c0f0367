#include "record_store.hpp"

#include <cstdio>
#include <stdexcept>

namespace exotune::console {

void MemoryStore::CreateParticipant(const ParticipantRecord& p) {
  if (p.code.empty()) throw std::runtime_error("a participant needs a code");
  for (const auto& q : participants_)
    if (q.code == p.code) throw std::runtime_error("participant " + p.code + " already exists");
  participants_.push_back(p);
}

std::vector<VersionRecord> MemoryStore::Versions(const std::string& code) {
  for (const auto& v : versions_)
    if (v.code == code) return v.list;
  return {};
}

int MemoryStore::SaveVersion(const std::string& code, const VersionRecord& v) {
  for (auto& e : versions_) {
    if (e.code != code) continue;
    VersionRecord r = v;
    r.version = e.list.empty() ? 1 : e.list.back().version + 1;
    e.list.push_back(r);
    return r.version;
  }
  VersionRecord r = v;
  r.version = 1;
  versions_.push_back({code, {r}});
  return 1;
}

int MemoryStore::StartSession(const std::string& code, double t_s, const SessionStart& start) {
  sessions_.push_back({code, start, t_s, -1, {}});
  return static_cast<int>(sessions_.size());
}

void MemoryStore::EndSession(int session, double t_s) {
  if (session >= 1 && session <= static_cast<int>(sessions_.size()))
    sessions_[static_cast<std::size_t>(session - 1)].end_s = t_s;
}

void MemoryStore::AddEvent(int session, const EventRecord& e) {
  if (session >= 1 && session <= static_cast<int>(sessions_.size()))
    sessions_[static_cast<std::size_t>(session - 1)].events.push_back(e);
}

std::vector<EventRecord> MemoryStore::Events(int session) {
  if (session >= 1 && session <= static_cast<int>(sessions_.size()))
    return sessions_[static_cast<std::size_t>(session - 1)].events;
  return {};
}

std::vector<SessionRecord> MemoryStore::Sessions(const std::string& code) {
  std::vector<SessionRecord> out;
  for (std::size_t i = sessions_.size(); i-- > 0;) {
    const auto& s = sessions_[i];
    if (s.code != code) continue;
    const int m = static_cast<int>(s.start_s / 60.0), sec = static_cast<int>(s.start_s) % 60;
    char b[128];
    std::snprintf(b, sizeof b, "#%zu  at %02d:%02d  %s  %zu events%s", i + 1, m, sec,
                  s.start.kind == SessionKind::kRefinement ? "refinement" : "acclimation",
                  s.events.size(), s.end_s < 0 ? "  (open)" : "");
    out.push_back({static_cast<int>(i + 1), b, s.start_s});
  }
  return out;
}

}  // namespace exotune::console
