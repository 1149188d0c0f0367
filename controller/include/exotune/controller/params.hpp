// The one parameter table of the control law (DESIGN.md section 3, STYLE.md R4).
//
// Every tunable of the law is one line of EXOTUNE_PARAM_TABLE below: its name in
// words, group, side, SI unit, display unit, bounds, default, whether it may change
// while assisting, and a one-line meaning. That line drives validation, the parameter
// file format, the DDS messages, the UI editor, the SQLite profiles and the
// optimizer's bounds. Adding a parameter is adding a line here (and using it).
//
// Conventions: angles in rad (displayed in degrees), flexion positive; stiffnesses
// per kilogram of body mass (the law is scaled by the participant's mass); sigmoid
// slopes w in 1/(unit of their argument), offsets phi dimensionless:
//   sigma(x; w, phi) = 1 / (1 + exp(-w*x + phi)), which is 0.5 at x = phi / w.
//
// @note Everything here is constexpr and allocation-free; safe on the real-time path.
#pragma once

#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <string_view>

namespace exotune::controller {

enum class ParamGroup : std::uint8_t {
  kGait,        // gait springs and their velocity sigmoids
  kSts,         // sit-to-stand spring and its modulations
  kDescent,     // task context: extension attenuation on descent
  kBlend,       // task context: gait / sit-to-stand blend
  kReset,       // task context: quiet-standing reset of the descent attenuation
  kHeelStrike,  // heel-strike detector
  kOutput,      // filters, torque limit, slew limit, level-of-assistance ramp
  kSafety,      // fault reactions and input supervision
};
inline constexpr std::array<std::string_view, 8> kParamGroupNames = {"Gait springs",
                                                                     "Sit-to-stand spring",
                                                                     "Descent modulation",
                                                                     "Gait-STS blend",
                                                                     "Standing reset",
                                                                     "Heel-strike detector",
                                                                     "Output",
                                                                     "Safety"};

// A parameter is shared by both hips, or belongs to one side. Per-side parameters come
// in left/right pairs of adjacent entries (left first) so a UI can lock them together.
enum class ParamSide : std::uint8_t { kBoth, kLeft, kRight };

struct ParamSpec {
  std::string_view name;  // dotted, stable: the key in files, DDS and SQLite
  ParamGroup group;
  ParamSide side;
  std::string_view unit;          // SI unit of the stored value
  std::string_view display_unit;  // unit shown to people
  double display_scale;           // display value = stored value * display_scale
  double min;                     // inclusive bounds, SI
  double max;
  double default_value;  // SI
  int decimals;          // display decimals
  bool live;             // may change while assisting (else: only when stopped)
  std::string_view doc;  // one-line meaning, in words a clinician understands
};

inline constexpr double kRadToDeg = 57.29577951308232;

// clang-format off
// X(Id, name, group, side, unit, display_unit, display_scale, min, max, default, decimals, live, doc)
#define EXOTUNE_PARAM_TABLE(X)                                                                       \
  X(kGaitKExtLeft, "gait.k_ext.left", kGait, kLeft, "N·m/kg/rad", "N·m/kg/rad", 1.0, 0.0, 5.0, 1.2, 2, true, \
    "Extension spring stiffness, left hip: how hard a flexed hip is pulled back toward the extension equilibrium.") \
  X(kGaitKExtRight, "gait.k_ext.right", kGait, kRight, "N·m/kg/rad", "N·m/kg/rad", 1.0, 0.0, 5.0, 1.2, 2, true, \
    "Extension spring stiffness, right hip: how hard a flexed hip is pulled back toward the extension equilibrium.") \
  X(kGaitThetaExtEqLeft, "gait.theta_ext_eq.left", kGait, kLeft, "rad", "deg", kRadToDeg, -0.35, 0.7, 0.05, 1, true, \
    "Extension spring equilibrium, left: hip angle below which the extension spring is silent.") \
  X(kGaitThetaExtEqRight, "gait.theta_ext_eq.right", kGait, kRight, "rad", "deg", kRadToDeg, -0.35, 0.7, 0.05, 1, true, \
    "Extension spring equilibrium, right: hip angle below which the extension spring is silent.") \
  X(kGaitKFlexLeft, "gait.k_flex.left", kGait, kLeft, "N·m/kg/rad", "N·m/kg/rad", 1.0, 0.0, 5.0, 1.5, 2, true, \
    "Flexion spring stiffness, left hip: how hard an extended hip is pulled forward toward the flexion equilibrium.") \
  X(kGaitKFlexRight, "gait.k_flex.right", kGait, kRight, "N·m/kg/rad", "N·m/kg/rad", 1.0, 0.0, 5.0, 1.5, 2, true, \
    "Flexion spring stiffness, right hip: how hard an extended hip is pulled forward toward the flexion equilibrium.") \
  X(kGaitThetaFlexEqLeft, "gait.theta_flex_eq.left", kGait, kLeft, "rad", "deg", kRadToDeg, -0.35, 0.7, 0.17, 1, true, \
    "Flexion spring equilibrium, left: hip angle above which the flexion spring is silent.") \
  X(kGaitThetaFlexEqRight, "gait.theta_flex_eq.right", kGait, kRight, "rad", "deg", kRadToDeg, -0.35, 0.7, 0.17, 1, true, \
    "Flexion spring equilibrium, right: hip angle above which the flexion spring is silent.") \
  X(kGaitWExt, "gait.w_ext", kGait, kBoth, "s/rad", "s/rad", 1.0, -20.0, 20.0, -3.0, 2, true, \
    "Extension timing slope: negative turns extension help on as the hip starts extending; larger magnitude is a sharper switch.") \
  X(kGaitPhiExt, "gait.phi_ext", kGait, kBoth, "1", "1", 1.0, -20.0, 20.0, 0.0, 2, true, \
    "Extension timing offset: shifts the hip velocity at which extension help is half on (phi/w); earlier or later in the stride.") \
  X(kGaitWFlex, "gait.w_flex", kGait, kBoth, "s/rad", "s/rad", 1.0, -20.0, 20.0, 3.0, 2, true, \
    "Flexion timing slope: how flexion help follows hip velocity (positive: more while flexing, negative: more while still extending, as at push-off); larger magnitude is a sharper switch.") \
  X(kGaitPhiFlex, "gait.phi_flex", kGait, kBoth, "1", "1", 1.0, -20.0, 20.0, 0.0, 2, true, \
    "Flexion timing offset: shifts the hip velocity at which flexion help is half on (phi/w); earlier or later push-off help.") \
  X(kStsKLeft, "sts.k.left", kSts, kLeft, "N·m/kg/rad", "N·m/kg/rad", 1.0, 0.0, 3.0, 0.7, 2, true, \
    "Sit-to-stand spring stiffness, left: extension help in proportion to thigh flexion when rising.") \
  X(kStsKRight, "sts.k.right", kSts, kRight, "N·m/kg/rad", "N·m/kg/rad", 1.0, 0.0, 3.0, 0.7, 2, true, \
    "Sit-to-stand spring stiffness, right: extension help in proportion to thigh flexion when rising.") \
  X(kStsWVel, "sts.w_vel", kSts, kBoth, "s/rad", "s/rad", 1.0, -20.0, 20.0, -4.0, 2, true, \
    "Rising velocity slope: negative gives help only while the hip extends (rising); positive also brakes the hip while it flexes (sitting down).") \
  X(kStsPhiVel, "sts.phi_vel", kSts, kBoth, "1", "1", 1.0, -20.0, 20.0, 0.0, 2, true, \
    "Rising velocity offset: how much extension speed is needed before sit-to-stand help is half on.") \
  X(kStsWTorso, "sts.w_torso", kSts, kBoth, "1/rad", "1/rad", 1.0, 0.0, 60.0, 20.0, 1, true, \
    "Trunk-lean slope: how sharply sit-to-stand help follows the forward lean of the trunk.") \
  X(kStsPhiTorso, "sts.phi_torso", kSts, kBoth, "1", "1", 1.0, -20.0, 20.0, 2.0, 2, true, \
    "Trunk-lean offset: forward lean (phi/w) at which sit-to-stand help is half on; the lean that signals 'I am getting up'.") \
  X(kDescentLambda, "descent.lambda", kDescent, kBoth, "1", "%", 100.0, 0.0, 1.0, 0.8, 0, true, \
    "Descent attenuation: share of the extension torque removed when a descent step is certain.") \
  X(kDescentWStep, "descent.w_step", kDescent, kBoth, "1/rad", "1/rad", 1.0, -60.0, 60.0, -25.0, 1, true, \
    "Step-length slope: negative means short steps (small inter-thigh angle at heel strike) read as descent.") \
  X(kDescentPhiStep, "descent.phi_step", kDescent, kBoth, "1", "1", 1.0, -20.0, 20.0, -5.0, 2, true, \
    "Step-length offset: inter-thigh angle at heel strike (phi/w) below which a step counts as descent.") \
  X(kDescentThighMin, "descent.thigh_min", kDescent, kBoth, "rad", "deg", kRadToDeg, -0.8, 0.5, -0.35, 1, true, \
    "Thigh range safeguard, low end: at heel strike both thighs must be above this for descent attenuation.") \
  X(kDescentThighMax, "descent.thigh_max", kDescent, kBoth, "rad", "deg", kRadToDeg, 0.0, 1.2, 0.52, 1, true, \
    "Thigh range safeguard, high end: a thigh above this at heel strike (a stair ascent step) disables descent attenuation.") \
  X(kBlendWSc, "blend.w_sc", kBlend, kBoth, "1/rad", "1/rad", 1.0, -60.0, 60.0, -20.0, 1, true, \
    "Symmetry slope: negative means both thighs together (small inter-thigh angle) reads as sit-to-stand or standing.") \
  X(kBlendPhiSc, "blend.phi_sc", kBlend, kBoth, "1", "1", 1.0, -20.0, 20.0, -3.0, 2, true, \
    "Symmetry offset: inter-thigh angle (phi/w) below which the sit-to-stand spring takes over from the gait springs.") \
  X(kBlendThighVelDiffMax, "blend.thigh_vel_diff_max", kBlend, kBoth, "rad/s", "deg/s", kRadToDeg, 0.0, 10.0, 1.0, 0, true, \
    "Symmetry velocity gate: thighs moving apart faster than this are walking, never sit-to-stand.") \
  X(kBlendSeatedThigh, "blend.seated_thigh", kBlend, kBoth, "rad", "deg", kRadToDeg, 0.5, 1.6, 1.2, 1, true, \
    "Seated threshold: both thighs flexed beyond this means seated, and sit-to-stand assistance is fully selected.") \
  X(kBlendEma, "blend.ema", kBlend, kBoth, "1", "1", 1.0, 0.001, 1.0, 0.1, 3, false, \
    "Blend smoothing per tick: exponential moving average coefficient of the blend (1 = no smoothing).") \
  X(kResetQuietBeta, "reset.quiet_beta", kReset, kBoth, "1", "1", 1.0, 0.5, 1.0, 0.9, 2, true, \
    "Quiet-standing blend: a smoothed blend above this (thighs together and still) counts as quiet standing.") \
  X(kResetTWait, "reset.t_wait", kReset, kBoth, "s", "s", 1.0, 0.0, 10.0, 1.0, 2, true, \
    "Standing wait: quiet standing this long starts clearing the descent attenuation.") \
  X(kResetTDecay, "reset.t_decay", kReset, kBoth, "s", "s", 1.0, 0.01, 10.0, 1.0, 2, true, \
    "Attenuation decay: after the wait, descent attenuation falls linearly to zero over this time.") \
  X(kHsThighAccel, "hs.thigh_accel", kHeelStrike, kBoth, "m/s²", "m/s²", 1.0, 1.0, 100.0, 12.0, 1, true, \
    "Heel-strike spike: thigh-normal acceleration transient (high-passed) that marks a heel strike.") \
  X(kHsTorsoAccel, "hs.torso_accel", kHeelStrike, kBoth, "m/s²", "m/s²", 1.0, 1.0, 100.0, 6.0, 1, true, \
    "Landing deceleration: pelvis vertical transient (high-passed) that marks a soft landing, as on stair descent.") \
  X(kHsHighPass, "hs.high_pass", kHeelStrike, kBoth, "Hz", "Hz", 1.0, 1.0, 50.0, 15.0, 1, false, \
    "Spike filter corner: acceleration below this frequency (posture, gravity, the swing itself) is ignored.") \
  X(kHsRefractory, "hs.refractory", kHeelStrike, kBoth, "s", "s", 1.0, 0.1, 2.0, 0.4, 2, true, \
    "Refractory time: a leg cannot strike twice within this time.") \
  X(kHsMinLead, "hs.min_lead", kHeelStrike, kBoth, "rad", "deg", kRadToDeg, -0.5, 0.5, 0.0, 1, true, \
    "Leading-leg margin: a heel strike is accepted only on a thigh ahead of the other by at least this.") \
  X(kOutVelCutoff, "output.vel_cutoff", kOutput, kBoth, "Hz", "Hz", 1.0, 1.0, 50.0, 10.0, 1, false, \
    "Velocity filter: 2nd-order Butterworth corner of the hip velocity the sigmoids see.") \
  X(kOutTorqueCutoff, "output.torque_cutoff", kOutput, kBoth, "Hz", "Hz", 1.0, 0.5, 30.0, 5.0, 1, false, \
    "Torque filter: 2nd-order Butterworth corner of the commanded torque.") \
  X(kOutTorqueLimit, "output.torque_limit", kOutput, kBoth, "N·m", "N·m", 1.0, 0.0, 25.0, 22.0, 1, true, \
    "Torque limit: the commanded torque never exceeds this in either direction (AK80-9 peak: 25 N·m).") \
  X(kOutSlewLimit, "output.slew_limit", kOutput, kBoth, "N·m/s", "N·m/s", 1.0, 1.0, 2000.0, 400.0, 0, true, \
    "Slew limit: fastest allowed change of the commanded torque.") \
  X(kOutLoaRateMax, "output.loa_rate_max", kOutput, kBoth, "1/s", "%/s", 100.0, 0.001, 1.0, 0.1, 1, true, \
    "Assistance ramp limit: the level of assistance never changes faster than this, whatever is requested.") \
  X(kSafetyFaultRamp, "safety.fault_ramp", kSafety, kBoth, "s", "s", 1.0, 0.01, 1.0, 0.2, 2, false, \
    "Fault ramp-down: on a fault, torque goes from its last value to zero over this time.") \
  X(kSafetyStaleTimeout, "safety.stale_timeout", kSafety, kBoth, "s", "ms", 1000.0, 0.004, 0.2, 0.02, 0, false, \
    "Stale-sensor timeout: a sensor sample older than this is treated as lost and latches a fault.")
// clang-format on

enum class ParamId : std::uint16_t {
#define EXOTUNE_PARAM_ENUM(id, ...) id,
  EXOTUNE_PARAM_TABLE(EXOTUNE_PARAM_ENUM)
#undef EXOTUNE_PARAM_ENUM
};

inline constexpr std::array kParamTable = {
#define EXOTUNE_PARAM_SPEC(id, name, group, side, unit, dunit, dscale, mn, mx, def, dec, live,     \
                           doc)                                                                    \
  ParamSpec{name, ParamGroup::group, ParamSide::side, unit, dunit, dscale, mn, mx, def, dec, live, \
            doc},
    EXOTUNE_PARAM_TABLE(EXOTUNE_PARAM_SPEC)
#undef EXOTUNE_PARAM_SPEC
};

inline constexpr std::size_t kParamCount = kParamTable.size();

constexpr const ParamSpec& Spec(ParamId id) { return kParamTable[static_cast<std::size_t>(id)]; }

// Index of a parameter by its name, or nullopt.
constexpr std::optional<ParamId> FindParam(std::string_view name) {
  for (std::size_t i = 0; i < kParamCount; ++i) {
    if (kParamTable[i].name == name) return static_cast<ParamId>(i);
  }
  return std::nullopt;
}

// FNV-1a over everything that defines the schema (names, sides, units, bounds, live):
// a console and a device with different tables see different hashes. Defaults and
// docs are not part of the schema.
constexpr std::uint64_t ComputeSchemaHash() {
  std::uint64_t h = 1469598103934665603ull;
  auto mix_byte = [&h](std::uint8_t b) {
    h ^= b;
    h *= 1099511628211ull;
  };
  auto mix_str = [&](std::string_view s) {
    for (char c : s) mix_byte(static_cast<std::uint8_t>(c));
    mix_byte(0);
  };
  auto mix_u64 = [&](std::uint64_t v) {
    for (int i = 0; i < 8; ++i) mix_byte(static_cast<std::uint8_t>(v >> (8 * i)));
  };
  for (const auto& s : kParamTable) {
    mix_str(s.name);
    mix_str(s.unit);
    mix_byte(static_cast<std::uint8_t>(s.side));
    mix_u64(std::bit_cast<std::uint64_t>(s.min));
    mix_u64(std::bit_cast<std::uint64_t>(s.max));
    mix_byte(s.live ? 1 : 0);
  }
  return h;
}
inline constexpr std::uint64_t kSchemaHash = ComputeSchemaHash();

namespace detail {
constexpr bool DefaultsInBounds() {
  for (const auto& s : kParamTable) {
    if (!(s.min <= s.default_value && s.default_value <= s.max)) return false;
    if (!(s.min < s.max)) return false;
  }
  return true;
}
constexpr bool NamesUnique() {
  for (std::size_t i = 0; i < kParamCount; ++i) {
    for (std::size_t j = i + 1; j < kParamCount; ++j) {
      if (kParamTable[i].name == kParamTable[j].name) return false;
    }
  }
  return true;
}
constexpr bool SidesPaired() {
  // A left entry is followed by its right twin, with the same group, unit and bounds.
  for (std::size_t i = 0; i < kParamCount; ++i) {
    const auto& s = kParamTable[i];
    if (s.side == ParamSide::kLeft) {
      if (i + 1 >= kParamCount) return false;
      const auto& r = kParamTable[i + 1];
      if (r.side != ParamSide::kRight || r.group != s.group || r.unit != s.unit || r.min != s.min ||
          r.max != s.max)
        return false;
    }
    if (s.side == ParamSide::kRight && (i == 0 || kParamTable[i - 1].side != ParamSide::kLeft))
      return false;
  }
  return true;
}
}  // namespace detail
static_assert(detail::DefaultsInBounds(), "every default lies within its bounds");
static_assert(detail::NamesUnique(), "parameter names are unique");
static_assert(detail::SidesPaired(), "per-side parameters come in adjacent left/right pairs");

// The twin of a per-side parameter (left <-> right), or the parameter itself if shared.
constexpr ParamId Twin(ParamId id) {
  const auto i = static_cast<std::size_t>(id);
  switch (kParamTable[i].side) {
    case ParamSide::kLeft:
      return static_cast<ParamId>(i + 1);
    case ParamSide::kRight:
      return static_cast<ParamId>(i - 1);
    case ParamSide::kBoth:
      break;
  }
  return id;
}

// Why a value or a set was refused. Stable numbers (DDS acks and SQLite carry them).
enum class ParamError : std::uint8_t {
  kOk = 0,
  kNonFinite = 1,
  kBelowMin = 2,
  kAboveMax = 3,
  kInconsistent = 4,  // a cross-parameter rule (e.g. descent.thigh_min < descent.thigh_max)
};
constexpr std::string_view ToString(ParamError e) {
  switch (e) {
    case ParamError::kOk:
      return "ok";
    case ParamError::kNonFinite:
      return "not a finite number";
    case ParamError::kBelowMin:
      return "below minimum";
    case ParamError::kAboveMax:
      return "above maximum";
    case ParamError::kInconsistent:
      return "inconsistent with another parameter";
  }
  return "unknown";
}

// One generic check, used by everyone (files, DDS, UI fields, storage).
constexpr ParamError ValidateParam(ParamId id, double value) {
  const auto& s = Spec(id);
  // (value != value) is NaN; constexpr-friendly isfinite.
  if (value != value || value == std::numeric_limits<double>::infinity() ||
      value == -std::numeric_limits<double>::infinity())
    return ParamError::kNonFinite;
  if (value < s.min) return ParamError::kBelowMin;
  if (value > s.max) return ParamError::kAboveMax;
  return ParamError::kOk;
}

// A complete parameter set: one value per table entry, in SI units.
struct ParamSet {
  std::array<double, kParamCount> values{};

  static constexpr ParamSet Defaults() {
    ParamSet p;
    for (std::size_t i = 0; i < kParamCount; ++i) p.values[i] = kParamTable[i].default_value;
    return p;
  }
  constexpr double operator[](ParamId id) const { return values[static_cast<std::size_t>(id)]; }
  constexpr double& operator[](ParamId id) { return values[static_cast<std::size_t>(id)]; }
  constexpr bool operator==(const ParamSet&) const = default;
};

// The result of validating a whole set: the first offending parameter and why.
struct SetValidation {
  ParamError error = ParamError::kOk;
  ParamId id = ParamId{0};
  constexpr bool ok() const { return error == ParamError::kOk; }
};

constexpr SetValidation ValidateSet(const ParamSet& p) {
  for (std::size_t i = 0; i < kParamCount; ++i) {
    const auto id = static_cast<ParamId>(i);
    const auto e = ValidateParam(id, p.values[i]);
    if (e != ParamError::kOk) return {e, id};
  }
  if (!(p[ParamId::kDescentThighMin] < p[ParamId::kDescentThighMax]))
    return {ParamError::kInconsistent, ParamId::kDescentThighMax};
  return {};
}
static_assert(ValidateSet(ParamSet::Defaults()).ok(), "the defaults form a valid set");

}  // namespace exotune::controller
