// Closed-form materials behind the MaterialPoint contract (small strain).
#pragma once

#include "fem/material_point.h"

namespace meniscus::fem
{
/// Isotropic linear elasticity, sigma = lambda tr(eps) I + 2 mu eps, with
/// lambda = E nu / ((1 + nu)(1 - 2 nu)) and mu = E / (2 (1 + nu)) (any text on linear
/// elasticity, e.g. Timoshenko & Goodier, Theory of Elasticity, 1970, ch. 1).
class LinearElasticMaterial : public MaterialPoint
{
public:
  /// youngs_modulus [Pa] > 0, poissons_ratio [-] in (-1, 0.5).
  LinearElasticMaterial(double youngs_modulus, double poissons_ratio);

  MaterialResponse               update(const Tensor<2, 3> &displacement_gradient_increment) override;
  void                           commit() override;
  void                           rollback() override;
  SymmetricTensor<2, 3>          stress() const override;
  void                           pack(std::vector<char> &buffer) const override;
  void                           unpack(const std::vector<char> &buffer, std::size_t &position) override;
  double                         cost() const override { return 1.0; }
  std::vector<std::string>       field_names() const override { return {}; }
  std::vector<double>            field_values() const override { return {}; }
  std::unique_ptr<MaterialPoint> clone() const override;

  const SymmetricTensor<4, 3> &stiffness() const { return stiffness_; }

private:
  SymmetricTensor<4, 3> stiffness_;
  SymmetricTensor<2, 3> committed_strain_, trial_strain_;
};

/// Cone matching of the Drucker-Prager surface to Mohr-Coulomb (friction angle phi, cohesion c):
/// outer: compression corners, inner: extension corners, plane_strain: same collapse load as
/// Mohr-Coulomb in plane strain with associated flow (de Souza Neto et al. 2008, sect. 6.4.6).
enum class ConeMatching
{
  outer,
  inner,
  plane_strain
};

struct DruckerPragerParameters
{
  double       youngs_modulus   = 1e7;   ///< E [Pa]
  double       poissons_ratio   = 0.3;   ///< nu [-]
  double       cohesion         = 1e4;   ///< initial cohesion c0 [Pa]
  double       friction_angle   = 0.0;   ///< phi [rad]
  double       dilatancy_angle  = 0.0;   ///< psi [rad], psi <= phi; psi = phi is associated flow
  double       hardening_modulus = 0.0;  ///< H = dc/d(eps_p_bar) [Pa]; negative softens
  double       residual_cohesion = 0.0;  ///< lower bound of c under softening [Pa]
  ConeMatching matching         = ConeMatching::plane_strain;
};

/// Drucker-Prager elastoplasticity with isotropic cohesion hardening/softening, following
/// E.A. de Souza Neto, D. Peric, D.R.J. Owen, Computational Methods for Plasticity, Wiley 2008,
/// sect. 8.3.3 (return mapping, Box 8.8) and 8.3.4 (consistent tangent):
///   yield      f = sqrt(J2(s)) + eta p - xi c(eps_p_bar) <= 0,  p = tr(sigma)/3 (tension positive)
///   potential  g = sqrt(J2(s)) + eta_bar p                      (eta_bar from the dilatancy angle)
///   hardening  c(eps_p_bar) = max(c_res, c0 + H eps_p_bar),  d eps_p_bar = xi d gamma.
/// Elastic predictor, then return to the smooth cone; if that return overshoots the apex
/// (sqrt(J2) would become negative) return to the apex instead, where the volumetric flow is
/// taken associated (d eps_v^p = eta d gamma). The apex is the tension cut-off of this law: the
/// largest mean tensile stress is xi c / eta. Both returns solve their scalar equation with a
/// local Newton iteration (exact in one step for linear hardening), and the tangent returned is the
/// algorithmic (consistent) one, which is what gives the global Newton its quadratic convergence.
class DruckerPragerMaterial : public MaterialPoint
{
public:
  explicit DruckerPragerMaterial(const DruckerPragerParameters &parameters);

  MaterialResponse               update(const Tensor<2, 3> &displacement_gradient_increment) override;
  void                           commit() override;
  void                           rollback() override;
  SymmetricTensor<2, 3>          stress() const override;
  void                           pack(std::vector<char> &buffer) const override;
  void                           unpack(const std::vector<char> &buffer, std::size_t &position) override;
  double                         cost() const override { return 1.0; }
  std::vector<std::string>       field_names() const override;
  std::vector<double>            field_values() const override;
  std::unique_ptr<MaterialPoint> clone() const override;

  /// Yield function f [Pa] at a stress (positive outside the elastic domain).
  double yield_function(const SymmetricTensor<2, 3> &stress, double equivalent_plastic_strain) const;
  double equivalent_plastic_strain() const { return trial_.equivalent_plastic_strain; }

  struct State
  {
    SymmetricTensor<2, 3> elastic_strain;
    double                equivalent_plastic_strain = 0.0;
    int                   regime = 0; ///< 0 elastic, 1 smooth cone, 2 apex (latest step)
  };

private:
  double cohesion(double eps_p_bar) const;
  double hardening_slope(double eps_p_bar) const;

  DruckerPragerParameters p_;
  double                  bulk_, shear_, eta_, eta_bar_, xi_;
  State                   committed_, trial_;
};

/// eta, xi of the cone for a friction (or dilatancy) angle [rad].
void drucker_prager_cone(double angle, ConeMatching matching, double &eta, double &xi);

/// Mobilised fraction of the Mohr-Coulomb strength of a stress (tension positive, as every
/// stress of this code) for cohesion c [Pa] >= 0 and friction angle phi [rad] in [0, pi/2):
///   f = (s1 - s3) / ((s1 + s3) sin(phi) + 2 c cos(phi)),
/// with s1 >= s3 the major and minor principal stresses taken compression positive (Coulomb's
/// criterion in principal stresses: f = 1 on the yield surface, 0 at an isotropic stress; e.g.
/// D.M. Wood, Soil Behaviour and Critical State Soil Mechanics, 1990, sect. 2.6). Beyond the
/// apex of the cone (denominator <= 0, a mean tension the cohesion cannot hold) f = +inf.
double mohr_coulomb_mobilisation(const SymmetricTensor<2, 3> &stress, double cohesion, double friction_angle);
} // namespace meniscus::fem
