#include "dem/homogenization.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include "dem/packing.h"

namespace meniscus::dem
{
namespace
{
// C_{ijkl} from a pair (a (x) b) : (c (x) d) contribution, written into Voigt with the
// symmetrisation over (ij) and (kl).
void add_outer(Mat6 &C, double k, const Vec3 &a, const Vec3 &b, const Vec3 &c, const Vec3 &d)
{
  for (int p = 0; p < 6; ++p)
    {
      const int i = voigt_i[p], j = voigt_j[p];
      const double ab = 0.5 * (a[i] * b[j] + a[j] * b[i]);
      for (int q = 0; q < 6; ++q)
        {
          const int kk = voigt_i[q], l = voigt_j[q];
          // a strain component eps_kl (tensor) enters as eps_kl + eps_lk for shear
          const double cd = (q < 3 ? 1.0 : 2.0) * 0.5 * (c[kk] * d[l] + c[l] * d[kk]);
          C(p, q) += k * ab * cd;
        }
    }
}
} // namespace

Mat6 secant_update(const Mat6 &C, const Vec6 &e, const Vec6 &ds, double floor, double min_strain)
{
  const Vec6   We = energy_weighted(e);
  const double ee        = e.dot(We);
  const double predicted = We.dot(C * e) / ee;
  if (!(e.norm() > min_strain) || !(predicted > 0.0))
    return C;
  const double measured = We.dot(ds) / ee;
  const double bounded  = std::clamp(measured, floor * predicted, predicted);
  const Vec6   target = ds + (bounded - measured) * e;
  return C + (target - C * e) * We.transpose() / ee;
}

Mat6 isotropic_stiffness(double E, double nu)
{
  const double lambda = E * nu / ((1 + nu) * (1 - 2 * nu)), mu = E / (2 * (1 + nu));
  Mat6 C = Mat6::Zero();
  for (int a = 0; a < 3; ++a)
    {
      for (int b = 0; b < 3; ++b)
        C(a, b) = lambda;
      C(a, a) += 2 * mu;
      C(a + 3, a + 3) = 2 * mu; // tensor shear strain: sigma_ij = 2 mu eps_ij
    }
  return C;
}

Vec6 singular_values(const Mat6 &C)
{
  // Square roots of the eigenvalues of C^T C, ascending: the 1e-6 ratio asked of them is 1e-12
  // in the squares, well above the eigensolver's round-off relative to the largest.
  const Eigen::SelfAdjointEigenSolver<Mat6> es(C.transpose() * C, Eigen::EigenvaluesOnly);
  return es.eigenvalues().cwiseMax(0.0).cwiseSqrt();
}

bool usable_tangent(const Mat6 &C)
{
  if (!C.allFinite())
    return false;
  const Vec6 sv = singular_values(C);
  return sv[0] > 1e-6 * sv[5];
}

bool guard_tangent(HomogenizedResponse &r, double fallback_modulus)
{
  if (usable_tangent(r.tangent))
    return false;
  double scale = 0.0;
  if (r.tangent.allFinite())
    scale = singular_values(r.tangent)[5];
  r.fallback = true;
  r.tangent  = isotropic_stiffness(std::max(fallback_modulus, 1e-3 * scale), 0.2);
  return true;
}

Mat6 network_stiffness(const PeriodicCell &cell)
{
  Mat6 C = Mat6::Zero();
  const auto &g = cell.grains;
  const double k_n = cell.material.normal_stiffness;
  const double k_t = cell.material.tangential_law == TangentialLaw::cundall_strack ? cell.material.tangential_stiffness : 0.0;
  for (std::size_t p = 0; p < cell.pairs().size(); ++p)
    {
      const Pair &P = cell.pairs()[p];
      if (!(P.state & (Pair::in_contact | Pair::has_bridge)))
        continue;
      const Vec3   l   = cell.branch(P);
      const double d   = l.norm();
      const Vec3   n   = l / d;
      const double gap = d - g.r[P.i] - g.r[P.j];
      if (gap < 0.0)
        {
          // d(force on j) = -k_n (n . de l) n - k_t P_t de l ;  d sigma = -(1/V) dF (x) l
          add_outer(C, k_n, n, l, n, l);
          if (!(P.state & Pair::sliding) && k_t > 0.0)
            {
              // tangential part: k_t (P_t)_ik l_j l_l, P_t = I - n n
              for (int e = 0; e < 3; ++e)
                {
                  const Vec3 ue = Vec3::Unit(e);
                  add_outer(C, k_t, ue, l, ue, l);
                }
              add_outer(C, -k_t, n, l, n, l);
            }
        }
      else if (P.state & Pair::has_bridge)
        {
          const auto &B = cell.bridges()[p].law;
          // force on j: f_c(gap) n;  -d f_c / d gap < 0 is a softening normal stiffness
          const double dfc = -B.prefactor * B.exp_b * B.a_over_r2 * std::exp(B.a_over_r2 * gap);
          add_outer(C, -dfc, n, l, n, l);
        }
    }
  return C / cell.volume();
}

double fabric_anisotropy(const PeriodicCell &cell)
{
  Mat3 F = Mat3::Zero();
  std::int64_t n = 0;
  for (const auto &P : cell.pairs())
    if (P.state & Pair::in_contact)
      {
        const Vec3 u = cell.branch(P).normalized();
        F += u * u.transpose();
        ++n;
      }
  if (n == 0)
    return 0.0;
  F /= n;
  const Mat3 a = 7.5 * (F - F.trace() / 3.0 * Mat3::Identity());
  return std::sqrt(1.5 * a.squaredNorm());
}

namespace
{
/// HomogenizationSettings::mass_scaling for the lifetime of the object: every grain gets the
/// mass of the heaviest; the destructor restores masses, inertias, density, time step and
/// dashpots exactly (the stored values, and gamma_n by the formula that made them). A cell
/// replicated during the update (PeriodicCell::max_grains) has appended copies of its grains,
/// so grain i takes the stored values of grain i mod n.
class MassScaling
{
public:
  MassScaling(PeriodicCell &cell, bool on) : cell_(cell), on_(on)
  {
    if (!on_)
      return;
    Grains &g = cell.grains;
    m_ = g.m, inv_m_ = g.inv_m, inv_i_ = g.inv_inertia;
    dt_ = cell.dt, density_ = cell.material.density;
    const double m_max = *std::max_element(g.m.begin(), g.m.end()), m_min = g.min_mass();
    double       total = 0.0;
    for (std::size_t i = 0; i < g.size(); ++i)
      {
        total += g.m[i];
        g.m[i] = m_max, g.inv_m[i] = 1.0 / m_max, g.inv_inertia[i] = 1.0 / (0.4 * m_max * g.r[i] * g.r[i]);
      }
    cell.material.density *= m_max * g.size() / total;
    cell.refresh_pair_damping();
    cell.dt = dt_ * std::sqrt(m_max / m_min);
  }
  ~MassScaling()
  {
    if (!on_)
      return;
    Grains &g = cell_.grains;
    const std::size_t n = m_.size();
    for (std::size_t i = 0; i < g.size(); ++i)
      g.m[i] = m_[i % n], g.inv_m[i] = inv_m_[i % n], g.inv_inertia[i] = inv_i_[i % n];
    cell_.material.density = density_;
    cell_.dt = dt_;
    cell_.refresh_pair_damping();
  }
  /// Time step during the scope over the true one [-].
  double dt_ratio() const { return on_ ? cell_.dt / dt_ : 1.0; }
  MassScaling(const MassScaling &) = delete;
  MassScaling &operator=(const MassScaling &) = delete;

private:
  PeriodicCell       &cell_;
  bool                on_;
  std::vector<double> m_, inv_m_, inv_i_;
  double              dt_ = 0.0, density_ = 0.0;
};
} // namespace

const char *increment_measure_name(IncrementMeasure m)
{
  return m == IncrementMeasure::largest_component ? "largest component" : "largest principal strain";
}

IncrementMeasure increment_measure_from_name(const std::string &name, const std::string &parameter)
{
  for (const auto m : {IncrementMeasure::largest_component, IncrementMeasure::largest_principal_strain})
    if (name == increment_measure_name(m))
      return m;
  throw InputError(parameter + " = '" + name + "' is not allowed: 'largest component' or 'largest principal strain'");
}

double increment_size(const Mat3 &H, IncrementMeasure m)
{
  if (m == IncrementMeasure::largest_component)
    return H.cwiseAbs().maxCoeff();
  const Eigen::SelfAdjointEigenSolver<Mat3> es(0.5 * (H + H.transpose()), Eigen::EigenvaluesOnly);
  return es.eigenvalues().cwiseAbs().maxCoeff();
}

HomogenizedResponse apply_increment(PeriodicCell &cell, const Mat3 &H, const HomogenizationSettings &s)
{
  HomogenizedResponse r;
  const MassScaling scaling(cell, s.mass_scaling);
  const double p      = std::max(std::abs(mean_pressure(cell.stress())), 1.0);
  const double d_mean = mean_diameter(cell.grains);
  const double rate   = s.inertial_number * std::sqrt(p / cell.material.density) / d_mean;
  const double per_step = std::min(rate * cell.dt, s.max_strain_per_step * scaling.dt_ratio());
  const double big    = H.cwiseAbs().maxCoeff();
  if (!std::isfinite(big))
    throw RunError("increment is not finite: its largest component is " + std::to_string(big));
  if (!(big <= s.max_increment_strain))
    throw RunError("increment too large for a quasi-static cell run: its largest component is " +
                   std::to_string(big) + ", above the maximum strain per update " +
                   std::to_string(s.max_increment_strain));
  const double size   = increment_size(H, s.increment_measure);
  const auto   n      = std::max<std::int64_t>(s.min_steps, static_cast<std::int64_t>(std::ceil(size / per_step)));
  const double own_damping = cell.local_damping;
  cell.max_grains = s.max_grains;
  cell.local_damping = s.increment_local_damping;
  cell.L = H / (n * cell.dt);
  cell.run(n);
  cell.L.setZero();
  r.steps = n;
  if (s.relax.max_steps > 0)
    {
      cell.local_damping = s.relax_local_damping;
      RelaxMonitor monitor(s.relax, cell.stress());
      r.relaxed = false;
      while (!r.relaxed && monitor.running())
        {
          cell.run(monitor.interval());
          r.relaxed = monitor.sample(cell.stress(), cell.unbalanced_force_ratio());
        }
      r.relax_steps = monitor.steps();
      r.steps += r.relax_steps;
    }
  cell.local_damping = own_damping;
  r.stress = 0.5 * (cell.stress() + cell.stress().transpose());
  const double coordination = 2.0 * cell.n_contacts() / cell.grains.size();
  if (!std::isfinite(r.stress.norm()))
    throw RunError("DEM cell stress is not finite after an increment");
  if (coordination < s.min_coordination)
    {
      r.fallback = true;
      r.tangent  = isotropic_stiffness(s.fallback_modulus, 0.2);
    }
  else
    {
      r.tangent = network_stiffness(cell);
      // A network with tension-softening bridges can lose positive definiteness; the FE side
      // must never see a singular operator.
      Eigen::SelfAdjointEigenSolver<Mat6> es(0.5 * (r.tangent + r.tangent.transpose()));
      if (!(es.eigenvalues().minCoeff() > 1e-6 * es.eigenvalues().maxCoeff()) || !r.tangent.allFinite())
        {
          r.fallback = true;
          r.tangent  = isotropic_stiffness(std::max(s.fallback_modulus, 1e-3 * es.eigenvalues().maxCoeff()), 0.2);
        }
    }
  return r;
}
} // namespace meniscus::dem
