// Helpers for the replay tests: hand-made logs, temporary files, reading the output CSV,
// and running the real exotune-design executable. Test code (POSIX).
#pragma once

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <charconv>
#include <cstdio>
#include <cstdlib>
#include <exotune/controller/params.hpp>
#include <exotune/io/param_file.hpp>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace exotune::replay::test {

inline constexpr double kDt_s = 0.004;  // 250 Hz

// A fresh directory per test, removed at the end.
class TempDir {
 public:
  TempDir() {
    std::string tmpl = (std::filesystem::temp_directory_path() / "exotune-replay-XXXXXX").string();
    path_ = mkdtemp(tmpl.data());
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  std::string File(const std::string& name) const { return path_ + "/" + name; }

 private:
  std::string path_;
};

inline void WriteText(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary);
  f << text;
}

inline std::string ReadText(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

// Shortest form that reads back to the same double.
inline std::string Num(double v) {
  char buf[40];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

// Replace field `col` (0-based) of file line `line` (1-based) in a CSV text.
inline void SetField(std::string& text, std::size_t line, std::size_t col, const std::string& v) {
  std::size_t b = 0;
  for (std::size_t l = 1; l < line; ++l) b = text.find('\n', b) + 1;
  for (std::size_t c = 0; c < col; ++c) b = text.find(',', b) + 1;
  std::size_t e = b;
  while (e < text.size() && text[e] != ',' && text[e] != '\n') ++e;
  text.replace(b, e - b, v);
}

// A log with a constant pose: `rows` rows at 250 Hz, columns in the given order, each
// row's value from `value(column, row)`.
template <class F>
std::string MakeLog(const std::vector<std::string>& columns, int rows, F value) {
  std::string s;
  for (std::size_t j = 0; j < columns.size(); ++j) s += (j ? "," : "") + columns[j];
  s += "\n";
  for (int i = 0; i < rows; ++i) {
    for (std::size_t j = 0; j < columns.size(); ++j) {
      s += j ? "," : "";
      s += columns[j] == "time_s" ? Num(i / 250.0) : value(columns[j], i);
    }
    s += "\n";
  }
  return s;
}

// A CSV read back: column name -> values (numbers).
struct Csv {
  std::vector<std::string> names;
  std::map<std::string, std::vector<double>> col;
  std::size_t rows() const { return col.empty() ? 0 : col.begin()->second.size(); }
  const std::vector<double>& operator[](const std::string& n) const { return col.at(n); }
};

inline Csv ReadCsv(const std::string& path) {
  Csv c;
  std::ifstream f(path);
  std::string line;
  std::getline(f, line);
  std::stringstream hs(line);
  for (std::string n; std::getline(hs, n, ',');) c.names.push_back(n);
  while (std::getline(f, line)) {
    std::stringstream rs(line);
    std::size_t j = 0;
    for (std::string v; std::getline(rs, v, ','); ++j) c.col[c.names.at(j)].push_back(std::stod(v));
  }
  return c;
}

inline void WriteParams(const std::string& path, const controller::ParamSet& p) {
  WriteText(path, io::ParamsToJson(p).dump(2));
}

struct RunResult {
  int status = -1;
  std::string out, err;
};

// Run exotune-design with the given arguments (after the program name).
inline RunResult RunDesign(const std::vector<std::string>& args, const std::string& dir) {
  const std::string exe = std::string(EXOTUNE_BINARY_DIR) + "/bin/exotune-design";
  const std::string out_path = dir + "/.stdout", err_path = dir + "/.stderr";
  const pid_t pid = fork();
  if (pid == 0) {
    const int o = open(out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int e = open(err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(o, 1);
    dup2(e, 2);
    std::vector<char*> argv = {const_cast<char*>(exe.c_str())};
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(exe.c_str(), argv.data());
    _exit(127);
  }
  int st = 0;
  waitpid(pid, &st, 0);
  RunResult r;
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
  r.out = ReadText(out_path);
  r.err = ReadText(err_path);
  return r;
}

}  // namespace exotune::replay::test
