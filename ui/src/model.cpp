#include <algorithm>
#include <cmath>
#include <exotune/ui/model.hpp>

namespace exotune::ui {

// [SECTION] TraceBuffer

TraceBuffer::TraceBuffer(std::size_t capacity) : t_(std::max<std::size_t>(capacity, 2)) {
  for (auto& v : v_) v.assign(t_.size(), 0.0f);
}

void TraceBuffer::Push(const TelemetrySample& s) {
  std::size_t slot;
  if (size_ < t_.size()) {
    slot = (head_ + size_) % t_.size();
    ++size_;
  } else {
    slot = head_;
    head_ = (head_ + 1) % t_.size();
  }
  t_[slot] = s.t_s;
  for (std::size_t c = 0; c < kChannelCount; ++c) v_[c][slot] = s.v[c];
}

void TraceBuffer::Clear() {
  head_ = 0;
  size_ = 0;
}

std::size_t TraceBuffer::LowerBound(double t) const {
  std::size_t lo = 0, hi = size_;
  while (lo < hi) {
    const std::size_t mid = lo + (hi - lo) / 2;
    if (time(mid) < t)
      lo = mid + 1;
    else
      hi = mid;
  }
  return lo;
}

// [SECTION] StrideStats

StrideStats::StrideStats(std::size_t keep) : keep_(std::max<std::size_t>(keep, 1)) {
  for (auto& c : current_) c.reserve(1024);
  for (auto& s : strides_) s.reserve(keep_);
}

void StrideStats::Clear() {
  for (int s = 0; s < 2; ++s) {
    strides_[static_cast<std::size_t>(s)].clear();
    current_[static_cast<std::size_t>(s)].clear();
    started_[static_cast<std::size_t>(s)] = false;
    stats_[static_cast<std::size_t>(s)] = SideStats{};
  }
}

void StrideStats::Add(const TelemetrySample& s) {
  for (int side = 0; side < 2; ++side) {
    const auto i = static_cast<std::size_t>(side);
    if (s.heel_strike[i]) {
      if (started_[i]) Close(side);
      current_[i].clear();
      started_[i] = true;
    }
    if (!started_[i]) continue;
    const Channel tau = side == 0 ? Channel::kTauCmdLeft : Channel::kTauCmdRight;
    const Channel pow = side == 0 ? Channel::kPowLeft : Channel::kPowRight;
    auto& cur = current_[i];
    if (!cur.empty() && s.t_s - first_t_s_[i] > kMaxStride_s) {
      // Standing or a missed strike: this is no stride; wait for the next strike.
      cur.clear();
      started_[i] = false;
      continue;
    }
    // Time relative to the strike keeps float precision over long sessions.
    const float t_rel = cur.empty() ? 0.0f : static_cast<float>(s.t_s - first_t_s_[i]);
    if (cur.empty()) first_t_s_[i] = s.t_s;
    cur.push_back({t_rel, s[tau], s[pow]});
  }
}

void StrideStats::Close(int side) {
  const auto i = static_cast<std::size_t>(side);
  const auto& cur = current_[i];
  if (cur.size() < 4) return;
  const double duration = static_cast<double>(cur.back()[0]);
  if (duration < kMinStride_s || duration > kMaxStride_s) return;
  Stride st;
  st.duration_s = duration;
  // Resample onto kBins phase points by linear interpolation.
  std::size_t k = 0;
  for (int b = 0; b < kBins; ++b) {
    const double t = duration * b / (kBins - 1);
    while (k + 2 < cur.size() && static_cast<double>(cur[k + 1][0]) < t) ++k;
    const auto& a = cur[k];
    const auto& c = cur[k + 1];
    const double span = static_cast<double>(c[0] - a[0]);
    const double f = span > 0 ? std::clamp((t - static_cast<double>(a[0])) / span, 0.0, 1.0) : 0.0;
    st.torque[static_cast<std::size_t>(b)] =
        static_cast<float>(static_cast<double>(a[1]) + f * static_cast<double>(c[1] - a[1]));
    st.power[static_cast<std::size_t>(b)] =
        static_cast<float>(static_cast<double>(a[2]) + f * static_cast<double>(c[2] - a[2]));
  }
  for (const auto& p : cur) {
    st.peak_ext = std::max(st.peak_ext, -static_cast<double>(p[1]));
    st.peak_flex = std::max(st.peak_flex, static_cast<double>(p[1]));
  }
  auto& ring = strides_[i];
  if (ring.size() >= keep_) ring.erase(ring.begin());
  ring.push_back(st);
  Recompute(side);
}

void StrideStats::Recompute(int side) {
  const auto i = static_cast<std::size_t>(side);
  const auto& ring = strides_[i];
  SideStats out;
  out.strides = static_cast<int>(ring.size());
  if (ring.empty()) {
    stats_[i] = out;
    return;
  }
  const double n = static_cast<double>(ring.size());
  for (std::size_t b = 0; b < static_cast<std::size_t>(kBins); ++b) {
    double st = 0, st2 = 0, sp = 0, sp2 = 0;
    for (const auto& r : ring) {
      st += r.torque[b];
      st2 += static_cast<double>(r.torque[b]) * r.torque[b];
      sp += r.power[b];
      sp2 += static_cast<double>(r.power[b]) * r.power[b];
    }
    const double mt = st / n, mp = sp / n;
    out.torque_Nm.mean[b] = static_cast<float>(mt);
    out.power_W.mean[b] = static_cast<float>(mp);
    // Sample SD (n - 1); 0 for a single stride.
    const double vt = n > 1 ? std::max(0.0, (st2 - n * mt * mt) / (n - 1)) : 0.0;
    const double vp = n > 1 ? std::max(0.0, (sp2 - n * mp * mp) / (n - 1)) : 0.0;
    out.torque_Nm.sd[b] = static_cast<float>(std::sqrt(vt));
    out.power_W.sd[b] = static_cast<float>(std::sqrt(vp));
  }
  double dur = 0;
  for (const auto& r : ring) {
    dur += r.duration_s;
    out.peak_extension_Nm = std::max(out.peak_extension_Nm, r.peak_ext);
    out.peak_flexion_Nm = std::max(out.peak_flexion_Nm, r.peak_flex);
  }
  out.stride_time_s = dur / n;
  stats_[i] = out;
}

// [SECTION] Model

std::string_view ToString(DeviceState s) {
  switch (s) {
    case DeviceState::kDisconnected:
      return "NOT CONNECTED";
    case DeviceState::kIdle:
      return "READY";
    case DeviceState::kAssisting:
      return "ASSISTING";
    case DeviceState::kFault:
      return "FAULT";
    case DeviceState::kEstop:
      return "STOPPED";
  }
  return "?";
}

int ParamsView::DraftChanges() const {
  int n = 0;
  for (std::size_t i = 0; i < controller::kParamCount; ++i)
    if (draft.values[i] != applied.values[i]) ++n;
  return n;
}

double SimPositiveWork::reduction() const {
  return normative_J > 0.0 ? 1.0 - bio_J / normative_J : std::nan("");
}

SimPositiveWork ComputeSimPositiveWork(const TraceBuffer& buf, double t0_s, double t1_s) {
  SimPositiveWork w;
  constexpr Channel kVel[2] = {Channel::kVelLeft, Channel::kVelRight};
  constexpr Channel kNorm[2] = {Channel::kNormLeft, Channel::kNormRight};
  constexpr Channel kBio[2] = {Channel::kBioLeft, Channel::kBioRight};
  const std::size_t i0 = buf.LowerBound(t0_s);
  for (std::size_t i = i0 == 0 ? 1 : i0; i < buf.size() && buf.time(i) <= t1_s; ++i) {
    const double dt = buf.time(i) - buf.time(i - 1);
    if (!(dt > 0.0) || dt > 0.1) continue;  // a gap (pause, reconnect) is no work
    bool any = false;
    for (std::size_t k = 0; k < 2; ++k) {
      const double v = buf.value(kVel[k], i), n = buf.value(kNorm[k], i), b = buf.value(kBio[k], i);
      if (!std::isfinite(v) || !std::isfinite(n) || !std::isfinite(b)) continue;
      w.normative_J += std::max(0.0, n * v) * dt;
      w.bio_J += std::max(0.0, b * v) * dt;
      any = true;
    }
    if (any) ++w.samples;
  }
  return w;
}

void ConsoleModel::AddTelemetry(const TelemetrySample& s) {
  traces.Push(s);
  strides.Add(s);
  now_s = s.t_s;
  device.sim_truth = s.sim_truth;
  if (s.heel_strike[0]) AddMarker(s.t_s, TraceMarker::Kind::kHeelStrikeLeft, {});
  if (s.heel_strike[1]) AddMarker(s.t_s, TraceMarker::Kind::kHeelStrikeRight, {});
}

void ConsoleModel::AddMarker(double t_s, TraceMarker::Kind kind, std::string label) {
  // Drop markers older than the trace buffer holds (amortised: in batches).
  if (markers.size() > 4096) {
    const double oldest = traces.oldest_time();
    auto it = std::find_if(markers.begin(), markers.end(),
                           [&](const TraceMarker& m) { return m.t_s >= oldest; });
    markers.erase(markers.begin(), it);
  }
  markers.push_back({t_s, kind, std::move(label)});
}

void ConsoleModel::Log(LogEntry::Level level, std::string text) {
  log.push_back({now_s, level, std::move(text)});
}

}  // namespace exotune::ui
