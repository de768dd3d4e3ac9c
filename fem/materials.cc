#include "fem/materials.h"

#include <cmath>
#include <limits>
#include <sstream>

namespace meniscus::fem
{
namespace
{
SymmetricTensor<2, 3> small_strain(const Tensor<2, 3> &H)
{
  return dealii::symmetrize(H);
}

void pack_tensor(std::vector<char> &buffer, const SymmetricTensor<2, 3> &t)
{
  for (unsigned int i = 0; i < 3; ++i)
    for (unsigned int j = i; j < 3; ++j)
      pack_value(buffer, t[i][j]);
}
void unpack_tensor(const std::vector<char> &buffer, std::size_t &pos, SymmetricTensor<2, 3> &t)
{
  for (unsigned int i = 0; i < 3; ++i)
    for (unsigned int j = i; j < 3; ++j)
      unpack_value(buffer, pos, t[i][j]);
}
} // namespace

// ---------------------------------------------------------------------------------------------
LinearElasticMaterial::LinearElasticMaterial(double E, double nu)
{
  if (!(E > 0.0) || !(nu > -1.0 && nu < 0.5))
    throw std::invalid_argument("linear elasticity needs E > 0 Pa and -1 < nu < 0.5");
  const double lambda = E * nu / ((1 + nu) * (1 - 2 * nu));
  const double mu     = E / (2 * (1 + nu));
  const auto   I      = dealii::unit_symmetric_tensor<3>();
  stiffness_          = lambda * dealii::outer_product(I, I) + 2 * mu * dealii::identity_tensor<3>();
}

MaterialResponse LinearElasticMaterial::update(const Tensor<2, 3> &H)
{
  trial_strain_ = committed_strain_ + small_strain(H);
  return {stiffness_ * trial_strain_, stiffness_};
}
void LinearElasticMaterial::commit() { committed_strain_ = trial_strain_; }
void LinearElasticMaterial::rollback() { trial_strain_ = committed_strain_; }
SymmetricTensor<2, 3> LinearElasticMaterial::stress() const { return stiffness_ * trial_strain_; }
void LinearElasticMaterial::pack(std::vector<char> &buffer) const { pack_tensor(buffer, committed_strain_); }
void LinearElasticMaterial::unpack(const std::vector<char> &buffer, std::size_t &position)
{
  unpack_tensor(buffer, position, committed_strain_);
  trial_strain_ = committed_strain_;
}
std::unique_ptr<MaterialPoint> LinearElasticMaterial::clone() const
{
  return std::make_unique<LinearElasticMaterial>(*this);
}

// ---------------------------------------------------------------------------------------------
void drucker_prager_cone(double angle, ConeMatching matching, double &eta, double &xi)
{
  const double s = std::sin(angle), c = std::cos(angle), t = std::tan(angle);
  switch (matching)
    {
      case ConeMatching::outer:
        eta = 6 * s / (std::sqrt(3.0) * (3 - s));
        xi  = 6 * c / (std::sqrt(3.0) * (3 - s));
        break;
      case ConeMatching::inner:
        eta = 6 * s / (std::sqrt(3.0) * (3 + s));
        xi  = 6 * c / (std::sqrt(3.0) * (3 + s));
        break;
      case ConeMatching::plane_strain:
        eta = 3 * t / std::sqrt(9 + 12 * t * t);
        xi  = 3 / std::sqrt(9 + 12 * t * t);
        break;
    }
}

DruckerPragerMaterial::DruckerPragerMaterial(const DruckerPragerParameters &p)
  : p_(p)
{
  const double E = p.youngs_modulus, nu = p.poissons_ratio;
  if (!(E > 0.0) || !(nu > -1.0 && nu < 0.5))
    throw std::invalid_argument("Drucker-Prager needs E > 0 Pa and -1 < nu < 0.5");
  if (!(p.cohesion >= 0.0) || p.friction_angle < 0.0 || p.friction_angle >= M_PI / 2 ||
      p.dilatancy_angle < 0.0 || p.dilatancy_angle > p.friction_angle)
    throw std::invalid_argument("Drucker-Prager needs c >= 0 Pa, 0 <= psi <= phi < 90 deg");
  bulk_  = E / (3 * (1 - 2 * nu));
  shear_ = E / (2 * (1 + nu));
  double xi_unused;
  drucker_prager_cone(p.friction_angle, p.matching, eta_, xi_);
  drucker_prager_cone(p.dilatancy_angle, p.matching, eta_bar_, xi_unused);
}

double DruckerPragerMaterial::cohesion(double e) const
{
  return std::max(p_.residual_cohesion, p_.cohesion + p_.hardening_modulus * e);
}
double DruckerPragerMaterial::hardening_slope(double e) const
{
  return p_.cohesion + p_.hardening_modulus * e > p_.residual_cohesion ? p_.hardening_modulus : 0.0;
}

double DruckerPragerMaterial::yield_function(const SymmetricTensor<2, 3> &sigma, double e) const
{
  const auto s = dealii::deviator(sigma);
  return std::sqrt(0.5 * (s * s)) + eta_ * dealii::trace(sigma) / 3 - xi_ * cohesion(e);
}

MaterialResponse DruckerPragerMaterial::update(const Tensor<2, 3> &H)
{
  const double K = bulk_, G = shear_;
  const auto   I  = dealii::unit_symmetric_tensor<3>();
  const auto   II = dealii::outer_product(I, I);
  const auto   Id = dealii::deviator_tensor<3>();

  const SymmetricTensor<2, 3> eps_e_trial = committed_.elastic_strain + small_strain(H);
  const SymmetricTensor<2, 3> eps_d       = dealii::deviator(eps_e_trial);
  const double                p_trial     = K * dealii::trace(eps_e_trial);
  const double                norm_eps_d  = eps_d.norm();
  const double                sqrt_J2     = std::sqrt(2.0) * G * norm_eps_d;
  const double                e_n         = committed_.equivalent_plastic_strain;

  trial_ = committed_;
  MaterialResponse r;
  const double phi_trial = sqrt_J2 + eta_ * p_trial - xi_ * cohesion(e_n);
  // Relative tolerance on the yield function so that the elastic/plastic decision does not flip
  // on round-off for a point sitting exactly on the surface.
  const double scale = std::max({std::abs(p_trial), sqrt_J2, xi_ * p_.cohesion, 1e-30});
  if (phi_trial <= 1e-12 * scale)
    {
      trial_.elastic_strain = eps_e_trial;
      trial_.regime         = 0;
      r.stress              = 2 * G * eps_d + p_trial * I;
      r.tangent             = 2 * G * Id + K * II;
      return r;
    }

  // Smooth-cone return: r(dg) = sqrt_J2 - G dg + eta (p_trial - K eta_bar dg) - xi c(e_n + xi dg).
  double dgamma = 0.0;
  double slope  = hardening_slope(e_n);
  for (int it = 0; it < 50; ++it)
    {
      const double e   = e_n + xi_ * dgamma;
      slope            = hardening_slope(e);
      const double res = sqrt_J2 - G * dgamma + eta_ * (p_trial - K * eta_bar_ * dgamma) - xi_ * cohesion(e);
      const double d   = -G - K * eta_ * eta_bar_ - xi_ * xi_ * slope;
      const double step = -res / d;
      dgamma += step;
      if (std::abs(res) <= 1e-13 * scale)
        break;
    }
  if (sqrt_J2 - G * dgamma >= 0.0 || eta_ <= 0.0)
    {
      const double A  = 1.0 / (G + K * eta_ * eta_bar_ + xi_ * xi_ * slope);
      const auto   D  = eps_d / norm_eps_d;
      const double f  = dgamma / (std::sqrt(2.0) * norm_eps_d);
      const SymmetricTensor<2, 3> s = (1.0 - G * dgamma / sqrt_J2) * (2 * G * eps_d);
      const double                p = p_trial - K * eta_bar_ * dgamma;
      trial_.elastic_strain            = s / (2 * G) + p / (3 * K) * I;
      trial_.equivalent_plastic_strain = e_n + xi_ * dgamma;
      trial_.regime                    = 1;
      r.stress  = s + p * I;
      r.tangent = 2 * G * (1 - f) * Id + 2 * G * (f - G * A) * dealii::outer_product(D, D) -
                  std::sqrt(2.0) * G * A * K * (eta_ * dealii::outer_product(D, I) + eta_bar_ * dealii::outer_product(I, D)) +
                  K * (1 - K * eta_ * eta_bar_ * A) * II;
      return r;
    }

  // Apex return (de Souza Neto Box 8.9), volumetric flow associated at the apex:
  // r(dev) = beta c(e_n + alpha dev) - p_trial + K dev, alpha = xi/eta, beta = xi/eta.
  const double alpha = xi_ / eta_, beta = xi_ / eta_;
  double       dev   = 0.0;
  for (int it = 0; it < 50; ++it)
    {
      const double e   = e_n + alpha * dev;
      slope            = hardening_slope(e);
      const double res = beta * cohesion(e) - p_trial + K * dev;
      dev -= res / (alpha * beta * slope + K);
      if (std::abs(res) <= 1e-13 * scale)
        break;
    }
  const double p                   = p_trial - K * dev;
  trial_.elastic_strain            = p / (3 * K) * I;
  trial_.equivalent_plastic_strain = e_n + alpha * dev;
  trial_.regime                    = 2;
  r.stress  = p * I;
  r.tangent = K * (1 - K / (K + alpha * beta * slope)) * II;
  return r;
}

void DruckerPragerMaterial::commit() { committed_ = trial_; }
void DruckerPragerMaterial::rollback() { trial_ = committed_; }

SymmetricTensor<2, 3> DruckerPragerMaterial::stress() const
{
  const auto &e = trial_.elastic_strain;
  return 2 * shear_ * dealii::deviator(e) + bulk_ * dealii::trace(e) * dealii::unit_symmetric_tensor<3>();
}

void DruckerPragerMaterial::pack(std::vector<char> &buffer) const
{
  pack_tensor(buffer, committed_.elastic_strain);
  pack_value(buffer, committed_.equivalent_plastic_strain);
  pack_value(buffer, committed_.regime);
}
void DruckerPragerMaterial::unpack(const std::vector<char> &buffer, std::size_t &position)
{
  unpack_tensor(buffer, position, committed_.elastic_strain);
  unpack_value(buffer, position, committed_.equivalent_plastic_strain);
  unpack_value(buffer, position, committed_.regime);
  trial_ = committed_;
}

std::vector<std::string> DruckerPragerMaterial::field_names() const
{
  return {"equivalent_plastic_strain [-]", "yield_regime [0 elastic, 1 cone, 2 apex]", "cohesion [Pa]"};
}
std::vector<double> DruckerPragerMaterial::field_values() const
{
  return {trial_.equivalent_plastic_strain, double(trial_.regime), cohesion(trial_.equivalent_plastic_strain)};
}
std::unique_ptr<MaterialPoint> DruckerPragerMaterial::clone() const
{
  return std::make_unique<DruckerPragerMaterial>(*this);
}
double mohr_coulomb_mobilisation(const SymmetricTensor<2, 3> &stress, double cohesion, double friction_angle)
{
  // Eigenvalues in descending order: the most tensile first, so compression-positive s1 = -e[2]
  // and s3 = -e[0].
  const auto   e  = dealii::eigenvalues(stress);
  const double s1 = -e[2], s3 = -e[0];
  const double strength = (s1 + s3) * std::sin(friction_angle) + 2.0 * cohesion * std::cos(friction_angle);
  if (!(strength > 0.0))
    return std::numeric_limits<double>::infinity();
  return (s1 - s3) / strength;
}
} // namespace meniscus::fem
