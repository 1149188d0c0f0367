#include "exotune/device/sim/sim_imu_port.hpp"

#include <algorithm>

namespace exotune::device::sim {

Status SimImuPort::Read(std::span<std::uint8_t> buf, std::size_t* n, Deadline) {
  std::lock_guard<std::mutex> l(mu_);
  *n = 0;
  if (lost_) return {StatusCode::kClosed, 0};
  if (rx_.empty()) return {StatusCode::kTimeout, 0};
  const std::size_t k = std::min(buf.size(), rx_.size());
  std::copy_n(rx_.begin(), k, buf.begin());
  rx_.erase(rx_.begin(), rx_.begin() + static_cast<std::ptrdiff_t>(k));
  *n = k;
  return Status::Ok();
}

Status SimImuPort::Write(std::span<const std::uint8_t> bytes, Deadline) {
  std::lock_guard<std::mutex> l(mu_);
  if (lost_) return {StatusCode::kClosed, 0};
  scratch_.clear();
  imu_.HandleHostBytes(bytes, &scratch_);
  rx_.insert(rx_.end(), scratch_.begin(), scratch_.end());
  return Status::Ok();
}

void SimImuPort::Stream(const ImuTruth& truth, bool corrupt) {
  std::lock_guard<std::mutex> l(mu_);
  if (lost_) return;
  scratch_.clear();
  imu_.EncodeSample(truth, &scratch_);
  if (corrupt) {
    // Flip the first payload byte of every packet (header: 75 65 set len).
    for (std::size_t i = 0; i + 4 < scratch_.size();) {
      const std::size_t len = scratch_[i + 3];
      scratch_[i + 4] ^= 0x5A;
      i += 4 + len + 2;
    }
  }
  streamed_ += scratch_.size();
  rx_.insert(rx_.end(), scratch_.begin(), scratch_.end());
  while (rx_.size() > kBufferLimit) rx_.pop_front();
}

void SimImuPort::Inject(std::span<const std::uint8_t> bytes) {
  std::lock_guard<std::mutex> l(mu_);
  if (lost_) return;
  rx_.insert(rx_.end(), bytes.begin(), bytes.end());
}

void SimImuPort::SetLost(bool lost) {
  std::lock_guard<std::mutex> l(mu_);
  lost_ = lost;
  if (lost) rx_.clear();
}

bool SimImuPort::streaming() {
  std::lock_guard<std::mutex> l(mu_);
  return imu_.streaming();
}

}  // namespace exotune::device::sim
