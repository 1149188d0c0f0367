// A writer process for the crash and two-process tests (not a product tool).
//
//   storage_writer_proc crash DB          save profiles, log events and store telemetry
//                                         chunks forever; print a line after each commit
//   storage_writer_proc contend DB NAME N save N profiles based on the latest version,
//                                         retrying on conflict; print each outcome
//
// Lines on stdout (each written with one write() after the call returned, so a line
// means "reported done"):
//   P <version> <k_ext_left>     a profile version was saved
//   E <event_id> <counter>       an event was logged
//   C <recording_id> <seq> <t0>  a telemetry chunk was stored
//   R                            the database is open and set up (crash); open, and
//                                waiting for one byte on stdin to start (contend)
//   X <latest_version>           a save was refused as a conflict (contend)
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <exotune/storage/store.hpp>
#include <random>
#include <string>
#include <thread>

namespace st = exotune::storage;
using exotune::controller::ParamId;
using exotune::controller::ParamSet;

namespace {

void Say(const std::string& line) {
  const std::string l = line + "\n";
  if (::write(1, l.data(), l.size()) < 0) std::_Exit(3);
}

// The value saved as version v (the test recomputes it to check content).
double KExtFor(int version) { return 0.5 + 0.01 * (version % 400); }

st::TelemetrySample Sample(std::int64_t t_us, int i) {
  st::TelemetrySample s;
  s.t_us = t_us;
  s.side[0].hip_rad = 0.001f * static_cast<float>(i % 300);
  s.side[1].hip_rad = -s.side[0].hip_rad;
  s.loa = 0.5f;
  return s;
}

int Crash(const std::string& db) {
  auto store = st::Store::Open(db);
  if (!store.FindParticipant("C01")) {
    st::NewParticipant p;
    p.code = "C01";
    p.body_mass_kg = 70.0;
    store.AddParticipant(p);
  }
  const auto session =
      store.StartSession({"C01", st::SessionKind::kRefinement, "crash-test", "t", {}, {}});
  const auto rec = store.StartRecording(session.id, 250.0);
  Say("R");
  std::int64_t seq = 0;
  std::int64_t t_us = 0;
  for (int i = 0;; ++i) {
    const auto latest = store.LatestVersion("C01");
    const int v = latest.value_or(0) + 1;
    st::SaveProfileRequest r;
    r.participant_code = "C01";
    r.params = ParamSet::Defaults();
    r.params[ParamId::kGaitKExtLeft] = KExtFor(v);
    r.based_on_version = latest;
    r.author = "crash";
    r.feedback_note = "v" + std::to_string(v);
    const auto meta = store.SaveProfile(r);
    Say("P " + std::to_string(meta.version) + " " + std::to_string(KExtFor(meta.version)));

    const auto id = store.AddEvent(session.id, {i, st::OperatorNote{"e" + std::to_string(i)}});
    Say("E " + std::to_string(id) + " " + std::to_string(i));

    std::vector<st::TelemetrySample> chunk;
    for (int k = 0; k < 50; ++k) chunk.push_back(Sample(t_us += 4000, k));
    store.AppendChunk(rec, seq, chunk);
    Say("C " + std::to_string(rec) + " " + std::to_string(seq) + " " +
        std::to_string(chunk.front().t_us));
    ++seq;
  }
}

int Contend(const std::string& db, const std::string& name, int n) {
  auto store = st::Store::Open(db);
  // Ready; wait for the test's go (one byte on stdin) so that both writers start together.
  Say("R");
  char go = 0;
  if (::read(0, &go, 1) != 1) return 4;
  std::mt19937 rng(static_cast<unsigned>(::getpid()));
  std::uniform_int_distribution<int> pause_us(0, 1500);
  int saved = 0;
  while (saved < n) {
    const auto latest = store.LatestVersion("C01");
    // Think time between reading and saving, as a clinician editing would have.
    std::this_thread::sleep_for(std::chrono::microseconds(pause_us(rng)));
    st::SaveProfileRequest r;
    r.participant_code = "C01";
    r.params = ParamSet::Defaults();
    r.params[ParamId::kGaitKExtLeft] = KExtFor(latest.value_or(0) + 1);
    r.based_on_version = latest;
    r.author = name;
    try {
      const auto meta = store.SaveProfile(r);
      Say("P " + std::to_string(meta.version) + " " + std::to_string(KExtFor(meta.version)));
      ++saved;
    } catch (const st::ConflictError& e) {
      Say("X " + std::to_string(e.latest_version()));
    }
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    if (argc == 3 && !std::strcmp(argv[1], "crash")) return Crash(argv[2]);
    if (argc == 5 && !std::strcmp(argv[1], "contend")) {
      return Contend(argv[2], argv[3], std::atoi(argv[4]));
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "storage_writer_proc: %s\n", e.what());
    return 1;
  }
  std::fprintf(stderr, "usage: storage_writer_proc crash DB | contend DB NAME N\n");
  return 2;
}
