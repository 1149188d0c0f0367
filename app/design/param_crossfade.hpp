// The cross-fade of parameter sets the daemon runs when a set is applied while assisting
// (app/controller/README.md, SetParams), shared with the replay (app/design/REPLAY.md) so
// that a replay of a recording follows the very same arithmetic, tick by tick, and
// reproduces the commanded torque bit for bit through a parameter change.
//
// Header-only, the law's types only (the daemon includes it without the design tool).
//
// Use, at each tick boundary, before Controller::Tick:
//   fade.Begin(new_set, 0.5)   // or fade.ApplyAtOnce(new_set, &law) when not assisting
//   fade.Step(dt_s, &law)      // every tick: SetParams of the blend while fading
// A fade begun while another is running starts from the blend in use (never a jump).
//
// @note real-time safe: no allocation, no exceptions, no I/O.
#pragma once

#include <algorithm>
#include <cstddef>
#include <exotune/controller/controller.hpp>

namespace exotune::replay {

class ParamCrossfade {
 public:
  // The set the law starts with (no fade).
  explicit ParamCrossfade(const controller::ParamSet& initial = controller::ParamSet::Defaults())
      : target_(initial), now_(initial) {}

  // Fade linearly from the set in use (the blend, when a fade runs) to `target` over
  // duration_s of the dt given to Step. duration_s <= 0 applies at the next Step.
  void Begin(const controller::ParamSet& target, double duration_s) noexcept {
    from_ = fading_ ? now_ : target_;
    target_ = target;
    duration_s_ = duration_s;
    t_s_ = 0.0;
    fading_ = true;
  }

  // Apply `target` now, ending any fade.
  void ApplyAtOnce(const controller::ParamSet& target, controller::Controller* law) noexcept {
    fading_ = false;
    target_ = target;
    now_ = target;
    law->SetParams(target);
  }

  // One tick of the fade (nothing when none runs): the blend at the time faded so far,
  // given to the law. A convex blend of two valid sets is valid (the bounds and the
  // thigh-range rule are linear), so SetParams never refuses it.
  void Step(double dt_s, controller::Controller* law) noexcept {
    if (!fading_) return;
    t_s_ += dt_s;
    const double w = duration_s_ > 0.0 ? std::min(1.0, t_s_ / duration_s_) : 1.0;
    for (std::size_t i = 0; i < controller::kParamCount; ++i) {
      now_.values[i] = from_.values[i] + w * (target_.values[i] - from_.values[i]);
    }
    if (w >= 1.0) {
      now_ = target_;
      fading_ = false;
    }
    law->SetParams(now_);
  }

  bool fading() const { return fading_; }
  const controller::ParamSet& target() const { return target_; }
  const controller::ParamSet& now() const { return now_; }  // the set the law has

 private:
  controller::ParamSet target_, now_, from_{};
  double duration_s_ = 0.0;
  double t_s_ = 0.0;
  bool fading_ = false;
};

}  // namespace exotune::replay
