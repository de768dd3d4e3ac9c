#include "fem/anderson.h"

#include <deal.II/lac/lapack_full_matrix.h>
#include <deal.II/lac/trilinos_vector.h>
#include <deal.II/lac/vector.h>

#include <cmath>

namespace meniscus::fem
{
template <typename VectorType>
AndersonMixer<VectorType>::AndersonMixer(unsigned int memory, double max_growth)
  : memory_(memory), max_growth_(max_growth)
{}

template <typename VectorType>
void AndersonMixer<VectorType>::forget_differences()
{
  dX_.clear();
  dF_.clear();
}

template <typename VectorType>
void AndersonMixer<VectorType>::reset()
{
  forget_differences();
  has_last_ = false;
}

template <typename VectorType>
bool AndersonMixer<VectorType>::accelerate(const VectorType &x, VectorType &f)
{
  if (memory_ == 0)
    return false;
  if (has_last_)
    {
      VectorType dx(x), df(f);
      dx.add(-1.0, x_last_);
      df.add(-1.0, f_last_);
      dX_.push_back(std::move(dx));
      dF_.push_back(std::move(df));
      if (dF_.size() > memory_)
        {
          dX_.pop_front();
          dF_.pop_front();
        }
    }
  x_last_   = x;
  f_last_   = f;
  has_last_ = true;
  const unsigned int m = history_size();
  if (m == 0)
    return false;
  // Normal equations of the small least-squares problem, with a relative Tikhonov shift so
  // that nearly dependent differences (a stalled iteration) give a bounded gamma.
  dealii::LAPACKFullMatrix<double> A(m, m);
  dealii::Vector<double>           b(m);
  double                           trace = 0;
  for (unsigned int i = 0; i < m; ++i)
    {
      for (unsigned int j = 0; j <= i; ++j)
        A(i, j) = A(j, i) = dF_[i] * dF_[j];
      b(i) = dF_[i] * f;
      trace += A(i, i);
    }
  if (!(trace > 0.0) || !std::isfinite(trace))
    {
      reset();
      return false;
    }
  for (unsigned int i = 0; i < m; ++i)
    A(i, i) += 1e-10 * trace / m;
  A.compute_lu_factorization();
  A.solve(b); // b holds gamma
  const double f_norm = f.l2_norm();
  VectorType   step(f);
  for (unsigned int j = 0; j < m; ++j)
    {
      step.add(-b(j), dX_[j]);
      step.add(-b(j), dF_[j]);
    }
  const double s = step.l2_norm();
  if (!std::isfinite(s) || s > max_growth_ * f_norm)
    {
      forget_differences(); // (x, f) stays the base of the next difference
      return false;
    }
  f = std::move(step);
  return true;
}

template class AndersonMixer<dealii::TrilinosWrappers::MPI::Vector>;
template class AndersonMixer<dealii::Vector<double>>;
} // namespace meniscus::fem
