#include "exotune/io/param_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace exotune::io {
namespace ctl = exotune::controller;

std::string SchemaHashHex() {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(ctl::kSchemaHash));
  return buf;
}

ParamFileContent ParamsFromJson(const nlohmann::json& doc, bool require_hash) {
  if (!doc.is_object()) throw std::runtime_error("parameter file: top level is not a JSON object");
  if (doc.contains("schema_hash")) {
    const auto& h = doc["schema_hash"];
    if (!h.is_string() || h.get<std::string>() != SchemaHashHex()) {
      throw std::runtime_error("parameter file: schema_hash " + h.dump() +
                               " does not match this build's parameter table (" + SchemaHashHex() +
                               ")");
    }
  } else if (require_hash) {
    throw std::runtime_error("parameter file: missing \"schema_hash\"");
  }
  if (!doc.contains("params") || !doc["params"].is_object())
    throw std::runtime_error("parameter file: missing \"params\" object");

  ParamFileContent out;
  std::vector<bool> seen(ctl::kParamCount, false);
  for (const auto& [name, value] : doc["params"].items()) {
    const auto id = ctl::FindParam(name);
    if (!id) throw std::runtime_error("parameter file: unknown parameter '" + name + "'");
    if (!value.is_number())
      throw std::runtime_error("parameter file: '" + name + "' is not a number: " + value.dump());
    const double v = value.get<double>();
    const auto err = ctl::ValidateParam(*id, v);
    if (err != ctl::ParamError::kOk) {
      const auto& s = ctl::Spec(*id);
      std::ostringstream msg;
      msg << "parameter file: '" << name << "' = " << v << " " << s.unit << " is "
          << ctl::ToString(err) << " (allowed " << s.min << " .. " << s.max << " " << s.unit << ")";
      throw std::runtime_error(msg.str());
    }
    out.params[*id] = v;
    seen[static_cast<std::size_t>(*id)] = true;
  }
  for (std::size_t i = 0; i < ctl::kParamCount; ++i) {
    if (!seen[i]) out.defaulted.emplace_back(ctl::kParamTable[i].name);
  }
  const auto set = ctl::ValidateSet(out.params);
  if (!set.ok()) {
    throw std::runtime_error("parameter file: '" + std::string(ctl::Spec(set.id).name) + "' is " +
                             std::string(ctl::ToString(set.error)));
  }
  if (doc.contains("provenance")) out.provenance = doc["provenance"];
  return out;
}

nlohmann::json ParamsToJson(const ctl::ParamSet& p, const nlohmann::json& provenance) {
  nlohmann::json doc;
  doc["schema_hash"] = SchemaHashHex();
  nlohmann::json params = nlohmann::json::object();
  for (std::size_t i = 0; i < ctl::kParamCount; ++i) {
    params[std::string(ctl::kParamTable[i].name)] = p.values[i];
  }
  doc["params"] = std::move(params);
  if (!provenance.is_null()) doc["provenance"] = provenance;
  return doc;
}

ParamFileContent ReadParamFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open parameter file '" + path + "'");
  nlohmann::json doc;
  try {
    in >> doc;
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error("parameter file '" + path + "' is not valid JSON: " + e.what());
  }
  try {
    return ParamsFromJson(doc);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error("'" + path + "': " + e.what());
  }
}

void WriteJsonAtomically(const std::string& path, const nlohmann::json& doc) {
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  const std::string text = doc.dump(2) + "\n";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw std::runtime_error("cannot create '" + tmp + "': " + std::strerror(errno));
  std::size_t off = 0;
  while (off < text.size()) {
    const ssize_t n = ::write(fd, text.data() + off, text.size() - off);
    if (n < 0) {
      if (errno == EINTR) continue;
      const int e = errno;
      ::close(fd);
      ::unlink(tmp.c_str());
      throw std::runtime_error("cannot write '" + tmp + "': " + std::strerror(e));
    }
    off += static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0 || ::close(fd) != 0) {
    ::unlink(tmp.c_str());
    throw std::runtime_error("cannot flush '" + tmp + "'");
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const int e = errno;
    ::unlink(tmp.c_str());
    throw std::runtime_error("cannot rename onto '" + path + "': " + std::strerror(e));
  }
}

}  // namespace exotune::io
