// exotune: the clinician's console (issue 7).
//
//   exotune [console] [--device ID] [--domain N] [--pki DIR] [--local-sim]
//           [--offscreen] [--size WxH] [--script FILE] [--screenshots DIR]
//           [--data DIR] [--frames N] [--duration S] [--font-scale F]
//           [--bench-frames N]
//
// Device: over the DDS link (app/link) by default, to the devices on --domain, secured
// with the identity "console" of --pki; --device ID connects to that one as soon as it
// is discovered. --local-sim: the law in this process instead (LocalSimSource), for
// deterministic screenshots; it is labelled LOCAL SIMULATION on screen.
//
// Desktop (default): a GLFW window. --offscreen: OSMesa, no display needed; with a
// script it runs the script and exits 0 (or 1 with the failing line). With --local-sim
// frames advance device time by a fixed 1/60 s, so a run gives the same pixels every
// time; over the link frames are paced at 60 Hz of real time.
// --bench-frames N: offscreen, every panel open, 60 s of telemetry in a 60 s window;
// prints ui.frame_ms_p50 and ui.frame_ms_p99 over N frames.
//
// Records: the exotune database, --db FILE (default: the storage library's default,
// the same file `exotune db` uses: $XDG_DATA_HOME/exotune/exotune.db, else
// ~/.local/share/exotune/exotune.db); session exports go to --export-dir (default:
// "exports" next to the database). --memory keeps them in memory only (not saved). A
// database that cannot be opened (not SQLite, foreign, corrupt, unwritable) is left
// untouched: the console says why and keeps the records in memory.
#include <imgui.h>
#include <imgui_internal.h>
#include <malloc.h>
#include <signal.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <ctime>
#include <exotune/io/normative_csv.hpp>
#include <exotune/io/param_file.hpp>
#include <exotune/ui/automation.hpp>
#include <exotune/ui/theme.hpp>
#include <exotune/ui/views.hpp>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "backend.hpp"
#include "console_app.hpp"
#include "local_sim_source.hpp"
#include "record_store.hpp"
#include "storage_record_store.hpp"
#ifdef EXOTUNE_HAVE_LINK
#include "link_device_source.hpp"
#endif

namespace {

using namespace exotune;
namespace fs = std::filesystem;

constexpr double kFrameDt_s = 1.0 / 60.0;  // offscreen: fixed, for determinism

// Ctrl-C / SIGTERM: leave the frame loop, end the session, flush the records.
volatile std::sig_atomic_t g_stop = 0;
extern "C" void OnStopSignal(int) { g_stop = 1; }

struct Options {
  bool offscreen = false;
  std::string size = "1280x800";
  std::string script, screenshots = ".", data;
  bool memory = false;  // --memory: records in memory only
  std::string db = storage::DefaultDbPath(), export_dir;
  int frames = 0;
  double duration_s = 0.0;
  float font_scale = 1.0f;
  int bench_frames = 0;
  bool local_sim = false;
  std::string params;  // --local-sim: the set the simulated device starts with
  std::string device_id, pki;
  unsigned domain = 0;
  int dds_receive_priority = 50;
  double wait_s = 10.0;
};

// The designed default profile (issue 3): what the local simulation starts from.
std::string DefaultProfilePath() {
  if (const char* env = std::getenv("EXOTUNE_ROOT"))
    return std::string(env) + "/assets/profiles/default.json";
#ifdef EXOTUNE_SOURCE_DIR
  return std::string(EXOTUNE_SOURCE_DIR) + "/assets/profiles/default.json";
#else
  return "assets/profiles/default.json";
#endif
}

// The device source the options ask for; nullptr with *err when it cannot be made.
std::unique_ptr<console::DeviceSource> MakeDeviceSource(
    const Options& o, const std::vector<controller::NormativeActivity>& normative,
    std::string* err) {
  if (o.local_sim || o.bench_frames > 0) {
    std::string path = o.params;
    if (path.empty()) path = DefaultProfilePath();
    controller::ParamSet p = controller::ParamSet::Defaults();
    if (path != "table") {
      try {
        p = io::ReadParamFile(path).params;
      } catch (const std::exception& e) {
        *err = e.what();
        return nullptr;
      }
    }
    return std::make_unique<console::LocalSimSource>(normative, p);
  }
#ifdef EXOTUNE_HAVE_LINK
  console::LinkDeviceSource::Options lo;
  lo.client.link.domain_id = o.domain;
  // Cyclone's receive thread at SCHED_FIFO when the process may (else a normal thread):
  // the telemetry p99 on a loaded machine (app/link/README.md "Telemetry latency").
  lo.client.link.dds_thread_fifo_priority = o.dds_receive_priority;
  if (!o.pki.empty()) {
    lo.client.link.security = link::SecurityFiles::FromPkiDir(o.pki, "console");
  } else {
    std::cerr << "exotune: no --pki: the link runs WITHOUT DDS Security (development only)\n";
  }
  try {
    auto src = std::make_unique<console::LinkDeviceSource>(lo);
    if (!o.device_id.empty()) {
      std::cerr << "exotune: waiting up to " << o.wait_s << " s for device " << o.device_id
                << " on DDS domain " << o.domain << "...\n";
      if (!src->WaitForDevice(o.device_id,
                              std::chrono::milliseconds(static_cast<long>(o.wait_s * 1000.0)))) {
        *err = "device " + o.device_id + " not found on DDS domain " + std::to_string(o.domain) +
               " (is exotune-controller running with --device-id " + o.device_id +
               ", the same --domain and a PKI of the same CA?)";
        return nullptr;
      }
    }
    return src;
  } catch (const std::exception& e) {
    *err = std::string("the DDS link: ") + e.what();
    return nullptr;
  }
#else
  (void)err;
  std::cerr << "exotune: built without the DDS link: using the local simulation\n";
  return std::make_unique<console::LocalSimSource>(normative);
#endif
}

std::string DefaultDataDir() {
  if (const char* env = std::getenv("EXOTUNE_ROOT")) return std::string(env) + "/assets/normative";
#ifdef EXOTUNE_SOURCE_DIR
  return std::string(EXOTUNE_SOURCE_DIR) + "/assets/normative";
#else
  return "assets/normative";
#endif
}

// The records: the database of --db, else (--memory, or it cannot be opened) memory.
std::unique_ptr<console::RecordStore> MakeRecordStore(const Options& o) {
  if (o.memory || o.bench_frames > 0) return std::make_unique<console::MemoryStore>();
  try {
    console::StorageStoreOptions so;
    so.export_dir = o.export_dir;
    auto s = console::StorageRecordStore::Open(o.db, so);
    std::cerr << "exotune: records in " << s->path() << "\n";
    return s;
  } catch (const std::exception& e) {
    std::cerr << "exotune: cannot use the database: " << e.what()
              << "\nexotune: records are kept IN MEMORY ONLY this run: nothing will be saved\n";
    return std::make_unique<console::MemoryStore>(std::string("Database not used: ") + e.what());
  }
}

int Run(const Options& o) {
  // The renderer reallocates its vertex buffers every frame. With glibc's default
  // threshold those blocks are mmap'ed and unmapped each time, and the page faults cost
  // more than drawing: keep them on the heap (measured: ~12 % of a frame in faults).
  mallopt(M_MMAP_THRESHOLD, 64 << 20);
  mallopt(M_TRIM_THRESHOLD, 128 << 20);
  int w = 1280, h = 800;
  if (std::sscanf(o.size.c_str(), "%dx%d", &w, &h) != 2) {
    std::cerr << "exotune: --size must be WxH, e.g. 1280x800\n";
    return 2;
  }
  std::vector<controller::NormativeActivity> normative;
  try {
    normative = io::ReadNormativeDir(o.data.empty() ? DefaultDataDir() : o.data);
  } catch (const std::exception& e) {
    std::cerr << "exotune: normative data: " << e.what() << " (the preview will be empty)\n";
  }

  IMGUI_CHECKVERSION();
  ImGui::CreateContext();
  ImGuiIO& io = ImGui::GetIO();
  io.IniFilename = nullptr;  // fixed layout; nothing to remember between runs
  io.ConfigFlags |= ImGuiConfigFlags_NavEnableKeyboard;
  const bool offscreen = o.offscreen || o.bench_frames > 0;
  std::string err;
  std::unique_ptr<ui::RenderBackend> backend =
      offscreen ? ui::MakeOffscreenBackend(w, h, &err)
                : ui::MakeDesktopBackend(w, h, "exotune console", &err);
  if (!backend) {
    std::cerr << "exotune: " << err << "\n";
    return 1;
  }
  if (offscreen) {
    ui::SetKeyMap(io);
    io.DeltaTime = static_cast<float>(kFrameDt_s);
    io.MousePos = ImVec2(-FLT_MAX, -FLT_MAX);
  }
  float scale = o.font_scale;
  const ui::FontStatus fonts = ui::LoadFonts(scale);
  if (!fonts.loaded) std::cerr << "exotune: " << fonts.message << "\n";
  ui::ApplyStyle(scale);
  backend->RebuildFontTexture();
  backend->SetClearColor(ui::kBackgroundRgb[0], ui::kBackgroundRgb[1], ui::kBackgroundRgb[2]);

  std::unique_ptr<console::DeviceSource> device = MakeDeviceSource(o, normative, &err);
  if (!device) {
    std::cerr << "exotune: " << err << "\n";
    return 1;
  }
  // Local simulation offscreen: a fixed step per frame (deterministic pixels). Over the
  // link, time is the device's and frames follow the wall clock.
  const bool fixed_step = offscreen && (o.local_sim || o.bench_frames > 0);
  std::unique_ptr<console::RecordStore> records = MakeRecordStore(o);
  console::RecordStore& store = *records;
  console::ConsoleApp app(*device, store, normative);
  if (!o.device_id.empty() && app.model().device.selected_id != o.device_id) {
    ui::UiIntents pick;
    pick.Push(ui::intent::SelectDevice{o.device_id});
    app.Execute(pick);
  }
  app.view().font_scale = scale;

  ui::WidgetRegistry registry;
  ui::SetWidgetRegistry(&registry);
  ui::ScriptRunner runner;
  const bool scripted = !o.script.empty();
  if (scripted && !runner.LoadFile(o.script, &err)) {
    std::cerr << "exotune: " << err << "\n";
    return 2;
  }
  if (scripted) {
    std::error_code ec;
    fs::create_directories(o.screenshots, ec);
    backend->SetReadback(true);
  }
  ui::ScriptHost host;
  host.query = [&](std::string_view q) { return app.Query(q); };
  host.echo = [](const std::string& s) { std::cout << s << "\n"; };
  host.screenshot = [&](const std::string& name, const std::string& window) -> std::string {
    int x = 0, y = 0, cw = 0, ch = 0;
    if (!window.empty()) {
      ImGuiWindow* win = ImGui::FindWindowByName(window.c_str());
      if (!win) return "no window \"" + window + "\"";
      x = static_cast<int>(win->Pos.x);
      y = static_cast<int>(win->Pos.y);
      cw = static_cast<int>(win->Size.x);
      ch = static_cast<int>(win->Size.y);
    }
    const std::string path = (fs::path(o.screenshots) / (name + ".png")).string();
    const std::string e = ui::WritePng(path, backend->Capture(x, y, cw, ch));
    if (e.empty()) std::cout << "screenshot: " << path << "\n";
    return e;
  };

  // Bench: fill 60 s of telemetry first, show it all in a 60 s window.
  double device_t = 0.0;
  if (o.bench_frames > 0) {
    app.Execute([] {
      ui::UiIntents i;
      i.Push(ui::intent::StartAssistance{});
      i.Push(ui::intent::SetLoaTarget{0.3, 0.1});
      return i;
    }());
    for (int k = 0; k < 3600; ++k) {
      device_t += kFrameDt_s;
      app.Update(device_t);
    }
    app.view().traces_window_s = 60.0;
  }

  std::vector<double> frame_ms;
  double cpu_update_ms = 0, cpu_draw_ms = 0, cpu_render_ms = 0;  // bench breakdown (CPU)
  auto cpu_now = [] {
    timespec ts{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
  };
  const auto t_start = std::chrono::steady_clock::now();
  int frame = 0;
  int exit_code = 0;
  ui::UiIntents intents;
  auto next_frame = t_start;
  struct sigaction sa {};
  sa.sa_handler = OnStopSignal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  for (;;) {
    if (g_stop) {
      std::cerr << "exotune: stopping (signal): ending the session, saving the records\n";
      ui::UiIntents end;
      end.Push(ui::intent::EndSession{});
      app.Execute(end);
      break;
    }
    if (offscreen && !fixed_step && o.bench_frames == 0) {
      next_frame += std::chrono::microseconds(16667);
      std::this_thread::sleep_until(next_frame);
    }
    const auto t0 = std::chrono::steady_clock::now();
    if (fixed_step || o.bench_frames > 0) {
      device_t += kFrameDt_s;
    } else {
      device_t = std::chrono::duration<double>(t0 - t_start).count();
    }
    const double c0 = cpu_now();
    app.Update(device_t);
    const double c1 = cpu_now();
    if (const float s = app.pending_font_scale(); s > 0.0f) {
      scale = s;
      ui::LoadFonts(scale);
      ui::ApplyStyle(scale);
      backend->RebuildFontTexture();
      app.view().font_scale = scale;
      app.clear_font_scale_request();
    }
    if (scripted) runner.BeforeFrame(io, registry, host);
    if (!backend->BeginFrame()) break;
    if (offscreen) io.DeltaTime = static_cast<float>(kFrameDt_s);
    ImGui::NewFrame();
    registry.BeginFrame();
    intents.Clear();
    ui::DrawConsole(app.model(), app.view(), intents);
    ImGui::Render();
    const double c2 = cpu_now();
    // Offscreen scripts rasterise only the frames they capture (see wants_render).
    if (!(offscreen && scripted && !runner.wants_render())) backend->EndFrame(ImGui::GetDrawData());
    const double c3 = cpu_now();
    cpu_update_ms += c1 - c0;
    cpu_draw_ms += c2 - c1;
    cpu_render_ms += c3 - c2;
    if (scripted) runner.AfterFrame(host);
    app.Execute(intents);
    const auto t1 = std::chrono::steady_clock::now();
    frame_ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
    ++frame;

    if (scripted && runner.done()) {
      if (runner.failed()) {
        std::cerr << "exotune: " << runner.error() << "\n";
        exit_code = 1;
      }
      break;
    }
    if (o.bench_frames > 0 && frame >= o.bench_frames) break;
    if (o.frames > 0 && frame >= o.frames) break;
    if (o.duration_s > 0 && device_t >= o.duration_s) break;
    if (offscreen && !scripted && o.bench_frames == 0 && o.frames == 0 && o.duration_s == 0) break;
  }

  if (o.bench_frames > 0 && !frame_ms.empty()) {
    // The first frames build the font texture and warm caches: not the steady state.
    std::vector<double> v(frame_ms.begin() + std::min<std::size_t>(10, frame_ms.size() - 1),
                          frame_ms.end());
    std::sort(v.begin(), v.end());
    auto pct = [&](double p) {
      return v[std::min(v.size() - 1, static_cast<std::size_t>(p * v.size()))];
    };
    std::printf("ui.frame_ms_p50 %.2f\nui.frame_ms_p99 %.2f\n", pct(0.50), pct(0.99));
    const double n = static_cast<double>(frame_ms.size());
    std::fprintf(stderr,
                 "exotune bench: %zu frames, %s; CPU per frame: update %.2f ms, views %.2f ms, "
                 "render %.2f ms (all threads); %d vertices\n",
                 v.size(), backend->Describe().c_str(), cpu_update_ms / n, cpu_draw_ms / n,
                 cpu_render_ms / n, ImGui::GetDrawData() ? ImGui::GetDrawData()->TotalVtxCount : 0);
    if (ImDrawData* dd = ImGui::GetDrawData()) {
      int cmds = 0;
      for (int i = 0; i < dd->CmdListsCount; ++i) cmds += dd->CmdLists[i]->CmdBuffer.Size;
      std::fprintf(stderr, "exotune bench: %d draw lists, %d draw calls, %d indices\n",
                   dd->CmdListsCount, cmds, dd->TotalIdxCount);
    }
  }
  ui::SetWidgetRegistry(nullptr);
  backend.reset();
  ImGui::DestroyContext();
  return exit_code;
}

}  // namespace

int main(int argc, char** argv) {
  // `./exotune console ARGS` passes ARGS; accept a leading "console" as well.
  std::vector<std::string> args(argv + 1, argv + argc);
  if (!args.empty() && args[0] == "console") args.erase(args.begin());
  CLI::App cli{"exotune: the clinician's console for the hip exoskeleton"};
  Options o;
  cli.add_flag("--offscreen", o.offscreen, "Render offscreen with OSMesa (no display needed)");
  cli.add_option("--size", o.size, "Window or image size WxH")->capture_default_str();
  cli.add_option("--script", o.script, "Run a script of UI actions (see ui/README.md)");
  cli.add_option("--screenshots", o.screenshots, "Folder for the script's screenshots")
      ->capture_default_str();
  cli.add_option("--data", o.data, "Normative data folder (default: assets/normative)");
  cli.add_option("--frames", o.frames, "Stop after N frames");
  cli.add_option("--duration", o.duration_s, "Stop after S seconds");
  cli.add_option("--font-scale", o.font_scale, "Font and size scale (high-DPI screens)")
      ->check(CLI::Range(0.75, 2.5));
  auto* db_opt =
      cli.add_option("--db", o.db, "Database file for the records")->capture_default_str();
  cli.add_flag("--memory", o.memory, "Keep the records in memory only (not saved)")
      ->excludes(db_opt);
  cli.add_option("--export-dir", o.export_dir,
                 "Folder for session exports (default: exports/ next to the database)");
  cli.add_option("--bench-frames", o.bench_frames,
                 "Benchmark: offscreen, N frames, print ui.frame_ms_p50/p99");
  cli.add_flag("--local-sim", o.local_sim,
               "Run the law in this process instead of connecting to a device");
  cli.add_option("--params", o.params,
                 "With --local-sim: parameter file it starts from (default: "
                 "assets/profiles/default.json; 'table' for the table's defaults)");
  cli.add_option("--device", o.device_id, "Connect to this device id over the DDS link");
  cli.add_option("--domain", o.domain, "DDS domain of the link (0-230)")->check(CLI::Range(0, 230));
  cli.add_option("--pki", o.pki,
                 "DDS Security files (app/link/make-dev-pki.sh layout; identity 'console')");
  cli.add_option("--dds-receive-priority", o.dds_receive_priority,
                 "SCHED_FIFO priority of the link's DDS receive thread when permitted (0: a "
                 "normal thread)")
      ->check(CLI::Range(0, 99))
      ->capture_default_str();
  cli.add_option("--wait", o.wait_s, "With --device: how long to wait for it [s]")
      ->capture_default_str();
  std::reverse(args.begin(), args.end());
  try {
    cli.parse(args);
  } catch (const CLI::ParseError& e) {
    // --help: 0; bad usage: 2, the status every exotune tool gives (CLI11's own codes are
    // 100 and up).
    const int rc = cli.exit(e);
    return rc == 0 ? 0 : 2;
  }
  try {
    return Run(o);
  } catch (const std::exception& e) {
    std::cerr << "exotune: " << e.what() << "\n";
    return 1;
  }
}
