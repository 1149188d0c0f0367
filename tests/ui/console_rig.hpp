// A ConsoleApp over the local simulation, driven frame by frame without a window: the
// rig of the console tests (tests/ui/test_console*.cpp). Test code.
#pragma once

#include <exotune/io/normative_csv.hpp>
#include <utility>
#include <vector>

#include "console_app.hpp"
#include "local_sim_source.hpp"
#include "record_store.hpp"

namespace exotune::console::testing {

inline constexpr double kFrame_s = 1.0 / 60.0;

inline const std::vector<controller::NormativeActivity>& Normative() {
  static const auto data = io::ReadNormativeDir(EXOTUNE_SOURCE_DIR "/assets/normative");
  return data;
}

struct ConsoleRig {
  explicit ConsoleRig(RecordStore& s) : store(s) {}
  LocalSimSource device{Normative()};
  RecordStore& store;
  ConsoleApp app{device, store, Normative()};
  double t = 0.0;
  void Run(double seconds) {
    for (double end = t + seconds; t < end;) {
      t += kFrame_s;
      app.Update(t);
    }
  }
  template <class T>
  void Do(T intent) {
    ui::UiIntents i;
    i.Push(std::move(intent));
    app.Execute(i);
  }
  double Q(const char* name) { return *app.Query(name); }
};

}  // namespace exotune::console::testing
