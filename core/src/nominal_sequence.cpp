#include "nominal_sequence.hpp"

#include <algorithm>
#include <cstring>
#include <utility>

namespace mppi {

NominalSequence::NominalSequence(int horizon, int nu, TailInit tail, std::vector<float> nominal,
                                 int history_capacity)
    : T_(horizon), nu_(nu), tail_(tail), nominal_(std::move(nominal)), capacity_(std::max(history_capacity, 0)) {
  nominal_.resize(static_cast<std::size_t>(nu_), 0.f);
  u_.assign(static_cast<std::size_t>(T_) * nu_, 0.f);
  command_.assign(static_cast<std::size_t>(nu_), 0.f);
  history_.assign(static_cast<std::size_t>(std::max(capacity_, 1)) * nu_, 0.f);
}

void NominalSequence::reset(const float* u_init) {
  if (u_init) {
    std::memcpy(u_.data(), u_init, sizeof(float) * u_.size());
  } else {
    for (int t = 0; t < T_; ++t)
      for (int j = 0; j < nu_; ++j)
        u_[static_cast<std::size_t>(t) * nu_ + j] = tail_ == TailInit::kZero ? 0.f : nominal_[j];
  }
  history_len_ = 0;
  publish();
}

void NominalSequence::publish() { std::memcpy(command_.data(), u_.data(), sizeof(float) * nu_); }

void NominalSequence::init_tail(float* last) const {
  switch (tail_) {
    case TailInit::kZero: for (int j = 0; j < nu_; ++j) last[j] = 0.f; break;
    case TailInit::kRepeat: break;  // the old u_{T-1} stays in place
    case TailInit::kNominal: for (int j = 0; j < nu_; ++j) last[j] = nominal_[j]; break;
  }
}

void NominalSequence::shift() {
  const int H = capacity_;
  if (H > 0) {
    if (history_len_ < H) {
      std::memcpy(&history_[static_cast<std::size_t>(history_len_) * nu_], command_.data(), sizeof(float) * nu_);
      ++history_len_;
    } else {
      std::memmove(history_.data(), history_.data() + nu_, sizeof(float) * (H - 1) * nu_);
      std::memcpy(&history_[static_cast<std::size_t>(H - 1) * nu_], command_.data(), sizeof(float) * nu_);
    }
  }
  if (T_ > 1) std::memmove(u_.data(), u_.data() + nu_, sizeof(float) * (T_ - 1) * nu_);
  init_tail(&u_[static_cast<std::size_t>(T_ - 1) * nu_]);
}

}  // namespace mppi
