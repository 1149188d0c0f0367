#include "replay_params.hpp"

#include <cmath>
#include <exotune/io/param_file.hpp>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "replay_log.hpp"

namespace exotune::replay {
namespace {

double OptionalSeconds(const nlohmann::json& doc, const char* key, double absent,
                       std::string_view name, std::size_t line) {
  if (!doc.contains(key)) return absent;
  const auto& v = doc[key];
  if (!v.is_number() || !std::isfinite(v.get<double>()) || v.get<double>() < 0.0)
    FailInput(name, line, "",
              std::string("\"") + key + "\" must be a number >= 0, got " + v.dump());
  return v.get<double>();
}

}  // namespace

const RecordedSet* RecordedParams::Find(std::uint64_t version) const {
  for (const auto& s : sets) {
    if (s.version == version) return &s;
  }
  return nullptr;
}

RecordedParams ParseRecordedParams(std::string_view text, std::string_view name) {
  RecordedParams out;
  out.name = std::string(name);
  std::size_t pos = 0, line = 0;
  while (pos < text.size()) {
    const std::size_t nl = text.find('\n', pos);
    const std::size_t end = nl == std::string_view::npos ? text.size() : nl;
    std::string_view s = text.substr(pos, end - pos);
    pos = end + 1;
    ++line;
    while (!s.empty() && (s.back() == '\r' || s.back() == ' ' || s.back() == '\t'))
      s.remove_suffix(1);
    if (s.find_first_not_of(" \t") == std::string_view::npos) continue;
    nlohmann::json doc;
    try {
      doc = nlohmann::json::parse(s);
    } catch (const nlohmann::json::exception& e) {
      FailInput(name, line, "", std::string("not a JSON object: ") + e.what());
    }
    if (!doc.is_object()) FailInput(name, line, "", "not a JSON object");
    RecordedSet set;
    set.line = line;
    if (!doc.contains("version") || !doc["version"].is_number_integer() ||
        doc["version"].get<std::int64_t>() < 1)
      FailInput(name, line, "",
                "\"version\" must be an integer >= 1, got " +
                    (doc.contains("version") ? doc["version"].dump() : std::string("nothing")));
    set.version = doc["version"].get<std::uint64_t>();
    if (const RecordedSet* twice = out.Find(set.version)) {
      FailInput(name, line, "",
                "version " + std::to_string(set.version) + " again (first on line " +
                    std::to_string(twice->line) + ")");
    }
    set.t_s = OptionalSeconds(doc, "t_s", -1.0, name, line);
    set.crossfade_s = OptionalSeconds(doc, "crossfade_s", 0.0, name, line);
    io::ParamFileContent content;
    try {
      content = io::ParamsFromJson(doc);
    } catch (const std::runtime_error& e) {
      std::string why = e.what();
      constexpr std::string_view kPrefix = "parameter file: ";
      if (why.compare(0, kPrefix.size(), kPrefix) == 0) why.erase(0, kPrefix.size());
      FailInput(name, line, "", "version " + std::to_string(set.version) + ": " + why);
    }
    if (!content.defaulted.empty()) {
      FailInput(name, line, "",
                "version " + std::to_string(set.version) + " lacks " +
                    std::to_string(content.defaulted.size()) + " parameter(s) (first: '" +
                    content.defaulted.front() + "'): a recorded set is a whole set");
    }
    set.params = content.params;
    out.sets.push_back(set);
  }
  if (out.sets.empty()) FailInput(name, 0, "", "no parameter set in the file");
  return out;
}

RecordedParams ReadRecordedParams(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open the recorded parameter sets", 0, "");
  std::stringstream ss;
  ss << in.rdbuf();
  return ParseRecordedParams(ss.str(), path);
}

ParamSchedule ResolveParamSchedule(const InputLog& log, const RecordedParams& sets) {
  ParamSchedule out;
  const auto& v = log.param_version;
  const RecordedSet* current = nullptr;
  for (std::size_t i = 0; i < log.rows; ++i) {
    if (i > 0 && v[i] == v[i - 1]) continue;
    const auto version = static_cast<std::uint64_t>(v[i]);
    current = sets.Find(version);
    if (current == nullptr) {
      FailInput(log.name, log.line_of(i), std::string(col::kParamVersion),
                "version " + std::to_string(version) + " is not in " + sets.name);
    }
    if (i == 0) {
      out.initial = current;
    } else {
      out.changes.push_back({i, current->crossfade_s, &current->params});
    }
  }
  return out;
}

std::vector<std::size_t> ParamVersionChanges(const InputLog& log) {
  std::vector<std::size_t> rows;
  const auto& v = log.param_version;
  for (std::size_t i = 1; i < v.size(); ++i) {
    if (v[i] != v[i - 1]) rows.push_back(i);
  }
  return rows;
}

}  // namespace exotune::replay
