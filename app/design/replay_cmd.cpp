// exotune-design replay (issue 8): run the law over a recorded sensor log and write every
// intermediate, or compare two profiles on the same log. Format: app/design/REPLAY.md.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <exotune/io/param_file.hpp>
#include <fstream>
#include <future>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "commands.hpp"
#include "replay_compare.hpp"
#include "replay_input.hpp"
#include "replay_log.hpp"
#include "replay_params.hpp"
#include "replay_run.hpp"

namespace exotune::design_cli {
namespace {
namespace ctl = exotune::controller;
namespace rp = exotune::replay;
using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

// CPU time of this process (all threads) or of this thread [s]: figures that a busy
// machine does not distort.
double CpuSeconds(clockid_t which) {
  timespec ts{};
  clock_gettime(which, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

ctl::ParamSet LoadParams(const std::string& path, const char* role) {
  if (path.empty()) {
    std::fprintf(stderr, "replay: no %s given: using the parameter table's defaults\n", role);
    return ctl::ParamSet::Defaults();
  }
  io::ParamFileContent content;
  try {
    content = io::ReadParamFile(path);
  } catch (const std::runtime_error& e) {
    throw std::invalid_argument(e.what());  // bad input: exit status 2
  }
  if (!content.defaulted.empty()) {
    std::fprintf(stderr,
                 "replay: note: %s lacks %zu parameter(s), table defaults used (first: %s)\n",
                 path.c_str(), content.defaulted.size(), content.defaulted.front().c_str());
  }
  return content.params;
}

struct Args {
  std::string params, input, out, compare, summary_json, recorded_params;
  bool follow_params = false;
  double mass_kg = ctl::Controller::kDefaultBodyMassKg;
  bool mass_given = false;  // --mass on the command line
  double loa = 1.0;
  bool loa_given = false;  // --loa on the command line
  bool settle = false;
  bool nan_as_fault = false;
  double rate_tolerance = 0.1;
  bool check_recorded = false;
  bool timing = false;
  int decimals = -1;
  unsigned threads = std::max(1u, std::min(8u, std::thread::hardware_concurrency()));
};

// Run the law over every row and write the output: the law runs on this thread a chunk
// ahead while `threads` threads format the previous chunk (formatting numbers is ~10x the
// law's cost), and this thread writes the chunk before that meanwhile. on_tick(i, output)
// is called on this thread, in order. The bytes are the same whatever the number of
// threads.
template <class OnTick>
void RunAndWrite(rp::Replay& replay, const rp::InputLog& log, rp::CsvWriter& w,
                 const rp::NumberFormat& format, unsigned threads, OnTick&& on_tick) {
  constexpr std::size_t kChunk = 8192;
  const std::size_t parts = std::max(1u, threads);
  const std::size_t part_rows = (kChunk + parts - 1) / parts;
  std::array<std::vector<ctl::ControllerOutput>, 2> outs;
  std::array<std::vector<rp::Column<char>>, 2> bufs;
  std::array<std::vector<std::size_t>, 2> lens;
  for (std::size_t k = 0; k < 2; ++k) {
    outs[k].resize(kChunk);
    bufs[k].resize(parts);
    for (auto& b : bufs[k]) b.resize(part_rows * rp::kMaxOutputRowChars);
    lens[k].assign(parts, 0);
  }
  auto format_part = [&](std::size_t slot, std::size_t first_row, std::size_t part,
                         std::size_t rows) {
    const std::size_t begin = std::min(rows, part * part_rows);
    const std::size_t end = std::min(rows, begin + part_rows);
    char* const start = bufs[slot][part].data();
    char* p = start;
    rp::OutputRowCache cache;  // this buffer's rows only
    for (std::size_t j = begin; j < end; ++j) {
      p = rp::FormatOutputRow(p, log.time_s[first_row + j], outs[slot][j], format, &cache);
    }
    lens[slot][part] = static_cast<std::size_t>(p - start);
  };
  auto format_chunk = [&](std::size_t slot, std::size_t first_row, std::size_t rows) {
    std::vector<std::future<void>> helpers;
    for (std::size_t part = 1; part < parts; ++part) {
      helpers.push_back(std::async(std::launch::async, format_part, slot, first_row, part, rows));
    }
    format_part(slot, first_row, 0, rows);
    for (auto& h : helpers) h.get();
  };
  auto write_slot = [&](std::size_t slot) {
    for (std::size_t part = 0; part < parts; ++part)
      w.Write(bufs[slot][part].data(), lens[slot][part]);
  };
  std::future<void> pending;
  std::size_t pending_slot = 0;
  for (std::size_t first = 0, chunk = 0; first < log.rows; first += kChunk, ++chunk) {
    const std::size_t slot = chunk % 2;
    const std::size_t rows = std::min(kChunk, log.rows - first);
    for (std::size_t j = 0; j < rows; ++j) {
      outs[slot][j] = replay.Step(first + j);
      on_tick(first + j, outs[slot][j]);
    }
    if (parts == 1) {
      format_chunk(slot, first, rows);
      write_slot(slot);
      continue;
    }
    // This chunk is formatted while the one before is written (its text is in the other
    // slot): the write's copy into the page cache is as costly as the formatting, and
    // done one after the other they left a CPU idle (2026-12-13: 0.21 s wall = CPU).
    const bool write_before = pending.valid();
    const std::size_t before = pending_slot;
    if (write_before) pending.get();
    pending = std::async(std::launch::async, format_chunk, slot, first, rows);
    pending_slot = slot;
    if (write_before) write_slot(before);
  }
  if (pending.valid()) {
    pending.get();
    write_slot(pending_slot);
  }
}

// s padded with spaces to `width` characters (not bytes: the units carry a '·').
std::string Pad(const std::string& s, std::size_t width) {
  std::size_t chars = 0;
  for (unsigned char c : s) chars += (c & 0xC0) != 0x80;
  return s + std::string(width > chars ? width - chars : 0, ' ');
}

std::string FaultText(ctl::Fault f) {
  return std::string(ctl::ToString(f)) + " (" + std::to_string(static_cast<unsigned>(f)) + ")";
}

int RunSingle(const Args& a, const rp::InputLog& log, const ctl::ParamSet& params,
              const rp::RunOptions& opt, Clock::time_point t_start, Clock::time_point t_parsed,
              double cpu_start_s) {
  rp::Replay replay(log, params, opt);
  rp::CsvWriter w(a.out);
  const auto format = rp::NumberFormat::Decimals(a.decimals);
  w.SetFormat(format);
  w.Header(rp::OutputColumnNames());
  const bool recorded = log.has_recorded_torque();
  double max_diff_Nm = 0.0;
  std::size_t first_diff_row = log.rows;
  std::size_t fault_row = log.rows;
  ctl::Fault first_fault = ctl::Fault::kNone;  // the law's may be cleared by the end
  const bool recorded_limit = log.has_recorded_limit();
  std::size_t first_limit_row = log.rows;
  double limit_want = 0.0, limit_got = 0.0;
  RunAndWrite(replay, log, w, format, a.threads,
              [&](std::size_t i, const ctl::ControllerOutput& o) {
                if (o.fault != ctl::Fault::kNone && fault_row == log.rows) {
                  fault_row = i;
                  first_fault = o.fault;
                }
                if (recorded) {
                  for (std::size_t s = 0; s < 2; ++s) {
                    const double want = log.recorded_tau_cmd_Nm[s][i];
                    const double got = o.side[s].tau_cmd_Nm;
                    if (got != want && !(std::isnan(got) && std::isnan(want))) {
                      if (first_diff_row == log.rows) first_diff_row = i;
                      max_diff_Nm = std::max(max_diff_Nm, std::abs(got - want));
                    }
                  }
                }
                if (recorded_limit && first_limit_row == log.rows &&
                    static_cast<double>(o.limit) != log.recorded_limit[i]) {
                  first_limit_row = i;
                  limit_want = log.recorded_limit[i];
                  limit_got = static_cast<double>(o.limit);
                }
              });
  w.Close();
  const auto t_done = Clock::now();
  const double cpu_done_s = CpuSeconds(CLOCK_PROCESS_CPUTIME_ID);

  std::fprintf(stderr, "replay: %zu rows at %g Hz (%.3f s) -> %s\n", log.rows, log.rate_hz,
               log.time_s.back() - log.time_s.front(), a.out.c_str());
  if (fault_row < log.rows) {
    std::fprintf(stderr, "replay: fault %s latched at line %zu (time_s %.6g)\n",
                 FaultText(first_fault).c_str(), log.line_of(fault_row), log.time_s[fault_row]);
  }
  int rc = 0;
  if (recorded) {
    if (first_diff_row == log.rows) {
      std::fprintf(stderr, "replay: the recorded tau_cmd_*_Nm are reproduced bit-for-bit\n");
    } else {
      std::fprintf(stderr,
                   "replay: the recorded tau_cmd_*_Nm differ from the replay from line %zu on "
                   "(max |difference| %.9g N·m)\n",
                   log.line_of(first_diff_row), max_diff_Nm);
      if (a.check_recorded) rc = 1;
    }
  } else if (a.check_recorded) {
    std::fprintf(stderr, "replay: --check-recorded: the log has no tau_cmd_l_Nm/tau_cmd_r_Nm\n");
    rc = 2;
  }
  if (recorded_limit) {
    if (first_limit_row == log.rows) {
      std::fprintf(stderr, "replay: the recorded limit codes are reproduced\n");
    } else {
      std::fprintf(stderr,
                   "replay: the recorded limit code differs from the replay's from line %zu on "
                   "(recorded %g, replayed %g)\n",
                   log.line_of(first_limit_row), limit_want, limit_got);
      if (a.check_recorded && rc == 0) rc = 1;
    }
  }

  if (a.timing) {
    // The law alone, on a fresh controller over the same parsed log (nothing written).
    rp::Replay law_only(log, params, opt);
    const auto t0 = Clock::now();
    const double cpu0_s = CpuSeconds(CLOCK_THREAD_CPUTIME_ID);
    double checksum = 0.0;
    for (std::size_t i = 0; i < log.rows; ++i) {
      const auto& o = law_only.Step(i);
      checksum += o.side[0].tau_cmd_Nm + o.side[1].tau_cmd_Nm;
    }
    const auto t1 = Clock::now();
    const double law_cpu_s = CpuSeconds(CLOCK_THREAD_CPUTIME_ID) - cpu0_s;
    const double n = static_cast<double>(log.rows);
    std::fprintf(stderr, "timing: rows %zu\n", log.rows);
    std::fprintf(stderr, "timing: read_parse_s %.6f\n", Seconds(t_start, t_parsed));
    std::fprintf(stderr, "timing: law_write_s %.6f\n", Seconds(t_parsed, t_done));
    std::fprintf(stderr, "timing: end_to_end_s %.6f\n", Seconds(t_start, t_done));
    std::fprintf(stderr, "timing: end_to_end_ticks_per_s %.0f\n", n / Seconds(t_start, t_done));
    std::fprintf(stderr, "timing: law_only_s %.6f\n", Seconds(t0, t1));
    std::fprintf(stderr, "timing: law_only_ticks_per_s %.0f\n", n / Seconds(t0, t1));
    std::fprintf(stderr, "timing: end_to_end_cpu_s %.6f\n", cpu_done_s - cpu_start_s);
    std::fprintf(stderr, "timing: law_only_cpu_s %.6f\n", law_cpu_s);
    std::fprintf(stderr, "timing: checksum %.17g\n", checksum);
  }
  return rc;
}

nlohmann::json ToJson(const rp::SideSummary& s) {
  return {{"peak_ext_Nm", s.peak_ext_Nm},
          {"peak_flex_Nm", s.peak_flex_Nm},
          {"strides", s.strides},
          {"pos_work_J_per_stride", s.pos_work_J_per_stride},
          {"neg_work_J_per_stride", s.neg_work_J_per_stride},
          {"pos_work_J", s.pos_work_J},
          {"neg_work_J", s.neg_work_J}};
}

int RunCompare(const Args& a, const rp::InputLog& log, const ctl::ParamSet& pa,
               const ctl::ParamSet& pb, const rp::RunOptions& opt) {
  rp::Replay ra(log, pa, opt);
  rp::RunOptions opt_b = opt;
  opt_b.param_changes = nullptr;  // B is the other profile throughout
  rp::Replay rb(log, pb, opt_b);
  const std::size_t n = log.rows;
  std::array<rp::Column<double>, 2> tau_a, tau_b;
  std::array<rp::Column<std::uint8_t>, 2> strikes;
  for (std::size_t s = 0; s < 2; ++s) {
    tau_a[s].resize(n);
    tau_b[s].resize(n);
    strikes[s].resize(n);
  }
  for (std::size_t i = 0; i < n; ++i) {
    const ctl::ControllerOutput& oa = ra.Step(i);
    const ctl::ControllerOutput& ob = rb.Step(i);
    for (std::size_t s = 0; s < 2; ++s) {
      tau_a[s][i] = oa.side[s].tau_cmd_Nm;
      tau_b[s][i] = ob.side[s].tau_cmd_Nm;
      strikes[s][i] = log.has_heel_strike(s) ? static_cast<std::uint8_t>(log.heel_strike[s][i])
                                             : static_cast<std::uint8_t>(oa.side[s].heel_strike);
    }
  }
  const std::array<rp::Column<double>, 2> vel = {rp::PowerVelocity(log, 0),
                                                 rp::PowerVelocity(log, 1)};

  rp::CsvWriter w(a.out);
  w.SetFormat(rp::NumberFormat::Decimals(a.decimals));
  std::vector<std::string> names = {"time_s"};
  for (const char* side : {"l", "r"}) {
    const std::string s = side;
    for (const std::string& n2 :
         {"hip_vel_" + s + "_rad_s", "heel_strike_" + s, "a_tau_cmd_" + s + "_Nm",
          "b_tau_cmd_" + s + "_Nm", "a_power_" + s + "_W", "b_power_" + s + "_W"})
      names.push_back(n2);
  }
  w.Header(names);
  for (std::size_t i = 0; i < n; ++i) {
    w.Reserve(16 * 26);
    w.Exact(log.time_s[i]);
    for (std::size_t s = 0; s < 2; ++s) {
      w.Number(vel[s][i]);
      w.Bit(strikes[s][i] != 0);
      w.Number(tau_a[s][i]);
      w.Number(tau_b[s][i]);
      w.Number(tau_a[s][i] * vel[s][i]);
      w.Number(tau_b[s][i] * vel[s][i]);
    }
    w.EndRow();
  }
  w.Close();

  const double dt = log.mean_step_s;
  nlohmann::json doc = {
      {"a", a.params}, {"b", a.compare}, {"input", a.input}, {"rows", n}, {"rate_hz", log.rate_hz}};
  const bool log_strikes = log.has_heel_strike(0) && log.has_heel_strike(1);
  doc["strides_from"] = log_strikes ? "heel_strike columns" : "profile A's heel-strike detector";
  std::printf("replay compare: A = %s, B = %s\n",
              a.params.empty() ? "(defaults)" : a.params.c_str(), a.compare.c_str());
  std::printf("  %zu ticks at %g Hz; strides from %s; power = commanded torque x %s\n", n,
              log.rate_hz, doc["strides_from"].get<std::string>().c_str(),
              log.has_hip_vel(0) ? "the log's hip_vel" : "the hip angle's central difference");
  std::printf("%-6s %-34s %12s %12s\n", "side", "metric", "A", "B");
  for (std::size_t s = 0; s < 2; ++s) {
    const char* side = s == 0 ? "left" : "right";
    const auto sa = rp::SummarizeSide(tau_a[s], vel[s], strikes[s], dt);
    const auto sb = rp::SummarizeSide(tau_b[s], vel[s], strikes[s], dt);
    const double cos = rp::CosineSimilarity(tau_a[s], tau_b[s]);
    auto row = [&](const char* metric, double va, double vb) {
      std::printf("%-6s %s %12.4f %12.4f\n", side, Pad(metric, 34).c_str(), va, vb);
    };
    row("peak extension torque [N·m]", sa.peak_ext_Nm, sb.peak_ext_Nm);
    row("peak flexion torque [N·m]", sa.peak_flex_Nm, sb.peak_flex_Nm);
    std::printf("%-6s %-34s %12zu %12zu\n", side, "strides", sa.strides, sb.strides);
    row("positive work per stride [J]", sa.pos_work_J_per_stride, sb.pos_work_J_per_stride);
    row("negative work per stride [J]", sa.neg_work_J_per_stride, sb.neg_work_J_per_stride);
    std::printf("%-6s %-34s %12.6f\n", side, "cosine similarity of torques", cos);
    doc[side] = {{"a", ToJson(sa)}, {"b", ToJson(sb)}, {"cosine_similarity", cos}};
  }
  if (!a.summary_json.empty()) {
    std::ofstream f(a.summary_json);
    f << doc.dump(2) << "\n";
    if (!f) throw std::runtime_error(a.summary_json + ": cannot write");
  }
  return 0;
}

}  // namespace

int RunReplay(int argc, char** argv) {
  Args a;
  CLI::App app{"Run the control law over a recorded sensor log (format: app/design/REPLAY.md)",
               "exotune-design replay"};
  app.add_option("--params", a.params, "parameter file (JSON); default: the table's defaults")
      ->check(CLI::ExistingFile);
  app.add_option("--input", a.input, "the log (CSV)")->required()->check(CLI::ExistingFile);
  app.add_option("--out", a.out, "output CSV: every intermediate, or the comparison")->required();
  app.add_option("--mass", a.mass_kg,
                 "participant body mass [kg] (ignored when the log has mass_kg)")
      ->capture_default_str();
  app.add_option("--loa", a.loa,
                 "level of assistance [0, 1], requested before the first tick; it ramps from 0 "
                 "at output.loa_rate_max as on the device (ignored when the log has "
                 "loa_target and loa_rate_per_s)")
      ->capture_default_str();
  app.add_flag("--settle", a.settle,
               "hold the first row until the level of assistance is reached (ticks not written)");
  app.add_option("--compare", a.compare,
                 "second parameter file: compare the two on the log (B never follows the "
                 "recorded parameter changes)")
      ->check(CLI::ExistingFile);
  app.add_option("--recorded-params", a.recorded_params,
                 "the parameter sets the log's param_version column refers to (default: "
                 "LOG.params.jsonl beside the log)");
  app.add_flag("--follow-recorded-params", a.follow_params,
               "with --params: start from that profile, then apply the recorded parameter "
               "changes at their ticks (without --params they are always applied)");
  app.add_option("--summary-json", a.summary_json, "with --compare: also write the summary here");
  app.add_flag("--nan-as-fault", a.nan_as_fault,
               "replay a non-finite sensor value as the fault it is on the device (else: error)");
  app.add_option("--rate-tolerance", a.rate_tolerance,
                 "largest relative deviation of a time step from the typical (median) step "
                 "(a daemon log's loop stalls: its dt_s is what the law used)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1000.0));
  app.add_flag("--check-recorded", a.check_recorded,
               "fail (exit 1) unless the log's tau_cmd_*_Nm are reproduced bit-for-bit (and its "
               "limit codes, when it has a limit column)");
  app.add_option("--decimals", a.decimals,
                 "write numbers rounded to N decimals (faster, smaller) instead of the shortest "
                 "form that reads back to the same double")
      ->check(CLI::Range(0, 12));
  app.add_option("--threads", a.threads, "threads formatting the output (the law runs on one)")
      ->capture_default_str()
      ->check(CLI::Range(1u, 64u));
  app.add_flag("--timing", a.timing, "print timings (parse, law and write, the law alone)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  a.loa_given = app.count("--loa") > 0;
  a.mass_given = app.count("--mass") > 0;

  try {
    const auto t_start = Clock::now();
    const double cpu_start_s = CpuSeconds(CLOCK_PROCESS_CPUTIME_ID);
    rp::ReadOptions ro;
    ro.nan_as_fault = a.nan_as_fault;
    ro.rate_tolerance = a.rate_tolerance;
    const rp::InputLog log = rp::ReadInputLog(a.input, ro);
    const auto t_parsed = Clock::now();
    if (log.has_loa() && a.loa_given) {
      std::fprintf(stderr,
                   "replay: note: the log has loa_target and loa_rate_per_s: the level of "
                   "assistance follows them, --loa is ignored\n");
    }
    if (log.has_mass() && a.mass_given) {
      std::fprintf(stderr,
                   "replay: note: the log has mass_kg: the body mass follows it, --mass is "
                   "ignored\n");
    }
    // Parameters: the recorded sets when the log refers to them and no profile is given
    // (or --follow-recorded-params), else --params (or the table's defaults) throughout.
    if (a.follow_params && !log.has_param_version()) {
      throw std::invalid_argument("--follow-recorded-params: " + a.input +
                                  " has no param_version column (no recorded parameter sets)");
    }
    const bool follow = log.has_param_version() && (a.params.empty() || a.follow_params);
    rp::RecordedParams recorded;
    rp::ParamSchedule schedule;
    ctl::ParamSet pa;
    if (follow) {
      const std::string path = a.recorded_params.empty()
                                   ? a.input + std::string(rp::kParamsSidecarSuffix)
                                   : a.recorded_params;
      if (!std::ifstream(path)) {
        throw rp::InputError(
            path + ": cannot open the parameter sets " + a.input +
                " refers to (its param_version column): give them with --recorded-params FILE, "
                "or a profile to use throughout with --params FILE",
            0, "");
      }
      recorded = rp::ReadRecordedParams(path);
      schedule = rp::ResolveParamSchedule(log, recorded);
      pa = a.params.empty() ? schedule.initial->params : LoadParams(a.params, "--params");
      std::fprintf(stderr,
                   "replay: parameters: %s%s, then %zu recorded change(s) applied at their ticks "
                   "(%s)\n",
                   a.params.empty() ? "the recording's version " : a.params.c_str(),
                   a.params.empty() ? std::to_string(schedule.initial->version).c_str() : "",
                   schedule.changes.size(), path.c_str());
    } else {
      pa = LoadParams(a.params, "--params");
      const auto changes = rp::ParamVersionChanges(log);
      if (!changes.empty()) {
        std::fprintf(stderr,
                     "replay: note: the log records %zu parameter change(s) (the first on line "
                     "%zu); not applied: %s is used throughout (--follow-recorded-params "
                     "applies them)\n",
                     changes.size(), log.line_of(changes.front()), a.params.c_str());
      }
      if (!a.recorded_params.empty()) {
        std::fprintf(stderr, "replay: note: --recorded-params is not used (%s)\n",
                     log.has_param_version() ? "--params is used throughout"
                                             : "the log has no param_version column");
      }
    }
    rp::RunOptions opt;
    opt.mass_kg = a.mass_kg;
    opt.loa = a.loa;
    opt.settle = a.settle;
    opt.param_changes = follow ? &schedule.changes : nullptr;
    if (a.compare.empty()) return RunSingle(a, log, pa, opt, t_start, t_parsed, cpu_start_s);
    const ctl::ParamSet pb = LoadParams(a.compare, "--compare");
    return RunCompare(a, log, pa, pb, opt);
  } catch (const rp::InputError& e) {
    std::fprintf(stderr, "exotune-design replay: error: %s\n", e.what());
    return 2;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "exotune-design replay: error: %s\n", e.what());
    return 2;
  }
}

}  // namespace exotune::design_cli
