// Anderson acceleration of a fixed-point iteration x <- x + f(x), here Newton's iteration with
// f = K^-1 r, whose tangent K is only approximate when the material is a DEM cell (the
// network stiffness scaled by one secant ratio): Newton then converges linearly, at a rate set
// by how far K is from the true tangent. Anderson mixing extrapolates from the last m steps:
//   gamma = argmin || f_k - sum_j gamma_j dF_j ||_2,   dF_j = f_{j+1} - f_j, dX_j = x_{j+1} - x_j,
//   x_{k+1} = x_k + f_k - sum_j gamma_j (dX_j + dF_j)
// (Anderson, J. ACM 12 (1965) 547; the "type II" form of Walker and Ni, SIAM J. Numer. Anal. 49
// (2011) 1715). For a linear problem with a fixed K it is GMRES-equivalent on the preconditioned
// system; with m = 1 it is a secant (Aitken-like) step along the last direction.
#pragma once

#include <deque>

namespace meniscus::fem
{
template <typename VectorType>
class AndersonMixer
{
public:
  /// memory m: how many previous steps the extrapolation uses (0: plain iteration).
  /// max_growth: an extrapolated step longer than this times |f_k| is refused (the history is
  /// dropped and f_k itself taken), a guard against noisy or nearly dependent differences.
  explicit AndersonMixer(unsigned int memory = 0, double max_growth = 10.0);

  /// Given the iterate x_k and its plain update f_k, replaces f by the accelerated update
  /// x_{k+1} - x_k. Returns whether an extrapolation was applied.
  bool accelerate(const VectorType &x, VectorType &f);

  /// Forget the history (after a line search or at a new load step).
  void reset();

  unsigned int history_size() const { return static_cast<unsigned int>(dF_.size()); }

private:
  void forget_differences();

  unsigned int            memory_;
  double                  max_growth_;
  std::deque<VectorType>  dX_, dF_;
  VectorType              x_last_, f_last_;
  bool                    has_last_ = false;
};
} // namespace meniscus::fem
