// Helpers for the link's process tests: an interactive child process (stdin/stdout
// lines), the device (the daemon) and client executables, and LinkOptions for the dev PKI.
// POSIX only; test code.
#pragma once

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <exotune/link/client.hpp>
#include <string>
#include <vector>

namespace exotune::link::test {

using ms = std::chrono::milliseconds;
using Clock = std::chrono::steady_clock;

inline LinkOptions Secured(int domain, const std::string& identity,
                           const std::string& pki = EXOTUNE_LINK_PKI) {
  LinkOptions o;
  o.domain_id = static_cast<std::uint32_t>(domain);
  o.security = SecurityFiles::FromPkiDir(pki, identity);
  return o;
}

// A child process whose stdin and stdout are pipes; stderr goes to a log file that is
// printed if the test fails to find what it waits for.
class Proc {
 public:
  explicit Proc(const std::vector<std::string>& argv) {
    int in[2], out[2];
    if (pipe(in) != 0 || pipe(out) != 0) return;
    char tmpl[] = "/tmp/exotune-link-test-XXXXXX";
    const int err = mkstemp(tmpl);
    err_path_ = tmpl;
    pid_ = fork();
    if (pid_ == 0) {
      dup2(in[0], 0);
      dup2(out[1], 1);
      if (err >= 0) dup2(err, 2);
      for (int fd : {in[0], in[1], out[0], out[1]}) close(fd);
      std::vector<char*> args;
      for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
      args.push_back(nullptr);
      execvp(args[0], args.data());
      _exit(127);
    }
    if (err >= 0) close(err);
    close(in[0]);
    close(out[1]);
    in_ = in[1];
    out_ = out[0];
  }
  ~Proc() {
    if (in_ >= 0) close(in_);
    if (out_ >= 0) close(out_);
    if (running()) {
      ::kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
    if (!err_path_.empty()) unlink(err_path_.c_str());
  }
  Proc(const Proc&) = delete;
  Proc& operator=(const Proc&) = delete;

  pid_t pid() const { return pid_; }
  bool running() const { return pid_ > 0 && !exited_; }

  // The next stdout line (without newline), or "" on timeout or EOF.
  std::string ReadLine(ms timeout) {
    const auto until = Clock::now() + timeout;
    for (;;) {
      const auto nl = buf_.find('\n');
      if (nl != std::string::npos) {
        std::string line = buf_.substr(0, nl);
        buf_.erase(0, nl + 1);
        return line;
      }
      const auto left = std::chrono::duration_cast<ms>(until - Clock::now()).count();
      if (left <= 0) return "";
      pollfd p{out_, POLLIN, 0};
      if (poll(&p, 1, static_cast<int>(left)) <= 0) continue;
      char tmp[4096];
      const ssize_t n = read(out_, tmp, sizeof tmp);
      if (n <= 0) return "";
      buf_.append(tmp, static_cast<std::size_t>(n));
    }
  }
  // Reads lines until one starts with prefix; "" on timeout.
  std::string WaitLine(const std::string& prefix, ms timeout) {
    const auto until = Clock::now() + timeout;
    while (Clock::now() < until) {
      std::string l = ReadLine(std::chrono::duration_cast<ms>(until - Clock::now()));
      if (l.rfind(prefix, 0) == 0) return l;
      if (l.empty() && !Alive()) return "";
    }
    return "";
  }
  // Sends one request line and returns the answer line.
  std::string Ask(const std::string& request, ms timeout = ms(15000)) {
    const std::string l = request + "\n";
    if (write(in_, l.data(), l.size()) != static_cast<ssize_t>(l.size())) return "";
    return ReadLine(timeout);
  }
  void Kill(int sig) {
    if (running()) ::kill(pid_, sig);
  }
  // Exit status (128+signal if killed), or -1 if still running after the timeout.
  int Wait(ms timeout) {
    const auto until = Clock::now() + timeout;
    while (Clock::now() < until) {
      int st = 0;
      const pid_t r = waitpid(pid_, &st, WNOHANG);
      if (r == pid_) {
        exited_ = true;
        return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
      }
      usleep(5000);
    }
    return -1;
  }
  std::string Stderr() const {
    std::string s;
    if (FILE* f = std::fopen(err_path_.c_str(), "r")) {
      char b[4096];
      std::size_t n;
      while ((n = std::fread(b, 1, sizeof b, f)) > 0) s.append(b, n);
      std::fclose(f);
    }
    return s.size() > 4000 ? s.substr(s.size() - 4000) : s;
  }

 private:
  bool Alive() {
    if (exited_) return false;
    int st = 0;
    if (waitpid(pid_, &st, WNOHANG) == pid_) exited_ = true;
    return !exited_;
  }
  pid_t pid_ = -1;
  int in_ = -1, out_ = -1;
  bool exited_ = false;
  std::string buf_, err_path_;
};

// argv for the device: the real daemon, `exotune-controller --sim` (the simulated
// exoskeleton: the same runtime, codecs and CAN frames as on the hardware) serving the
// secured link, with --events (READY, CONSOLE_LOST, CONSOLE_BACK on stdout). A loop stall
// of a loaded CI machine (~100 ms, app/controller/README.md) must not latch the overrun
// fault here: these tests are about the link, the overrun fault has its own. Optionally
// prefixed (e.g. ip netns exec NS).
inline std::vector<std::string> DeviceArgs(int domain, const std::string& id,
                                           std::vector<std::string> extra = {},
                                           std::vector<std::string> prefix = {}) {
  std::vector<std::string> a = prefix;
  for (const std::string& s :
       {std::string(EXOTUNE_LINK_DAEMON), std::string("--sim"), std::string("--device-id"), id,
        std::string("--domain"), std::to_string(domain), std::string("--pki"),
        std::string(EXOTUNE_LINK_PKI), std::string("--overrun-fault-ms"), std::string("500"),
        std::string("--events")})
    a.push_back(s);
  for (auto& e : extra) a.push_back(e);
  return a;
}

// Waits for the daemon's READY line (start-up over, link serving) and returns its state
// ("ready" when healthy), or "" if it never came.
inline std::string WaitReady(Proc& device, ms timeout = ms(15000)) {
  const std::string l = device.WaitLine("READY ", timeout);
  const auto p = l.find(" state=");
  return p == std::string::npos ? "" : l.substr(p + 7);
}

inline std::vector<std::string> ClientArgs(int domain, std::vector<std::string> extra = {},
                                           std::vector<std::string> prefix = {}) {
  std::vector<std::string> a = prefix;
  for (const std::string& s :
       {std::string(EXOTUNE_LINK_CLIENT), std::string("--domain"), std::to_string(domain),
        std::string("--pki"), std::string(EXOTUNE_LINK_PKI)})
    a.push_back(s);
  for (auto& e : extra) a.push_back(e);
  return a;
}

// The value of key=... in a line of the test client ("" if absent).
inline std::string Field(const std::string& line, const std::string& key) {
  const std::string k = " " + key + "=";
  auto p = line.find(k);
  if (p == std::string::npos) return "";
  p += k.size();
  if (p < line.size() && line[p] == '"') {
    const auto e = line.find('"', p + 1);
    return line.substr(p + 1, e - p - 1);
  }
  const auto e = line.find(' ', p);
  return line.substr(p, e == std::string::npos ? std::string::npos : e - p);
}

}  // namespace exotune::link::test
