// A periodic capillary DEM cell behind the finite-element material-point contract.
//
// Trial/commit: the point keeps its committed cell untouched; every update() (each Newton
// iteration, each line-search trial) copies it and drives the copy through the increment
// measured from the committed state. commit() moves the accepted trial cell into place, so the
// accepted iteration is never recomputed; rollback() drops it.
#pragma once

#include <chrono>
#include <memory>

#include "dem/homogenization.h"
#include "fem/material_point.h"

namespace meniscus::coupling
{
/// Which operator update() returns as the tangent.
enum class TangentKind
{
  network,        ///< contact-network stiffness (normal and tangential springs, bridge softening)
  scaled_network, ///< network stiffness times the measured secant ratio along the increment
  perturbation    ///< finite differences of extra cell runs (6 in 3D; costly, for checks)
};

struct DemPointSettings
{
  dem::HomogenizationSettings homogenization;
  TangentKind tangent = TangentKind::network;
  double perturbation = 1e-5; ///< strain of each finite-difference run [-]
};

class DemMaterialPoint : public fem::MaterialPoint
{
public:
  DemMaterialPoint(std::shared_ptr<const DemPointSettings> settings, dem::PeriodicCell cell);

  fem::MaterialResponse update(const fem::Tensor<2, 3> &displacement_gradient_increment) override;
  void commit() override;
  void rollback() override;
  fem::SymmetricTensor<2, 3> stress() const override;
  void pack(std::vector<char> &buffer) const override;
  void unpack(const std::vector<char> &buffer, std::size_t &position) override;
  double cost() const override;
  std::vector<std::string> field_names() const override;
  std::vector<double> field_values() const override;
  std::unique_ptr<fem::MaterialPoint> clone() const override;

  const dem::PeriodicCell &committed_cell() const { return committed_; }
  const dem::HomogenizedResponse &last_response() const { return trial_ok_ ? trial_response_ : committed_response_; }

private:
  std::vector<double> fields_of(const dem::PeriodicCell &c, const dem::HomogenizedResponse &r, double wall) const;

  std::shared_ptr<const DemPointSettings> settings_;
  dem::PeriodicCell         committed_, trial_;
  dem::HomogenizedResponse  committed_response_, trial_response_;
  bool                      trial_ok_ = false;
  /// Secant ratio alpha = (d sigma : d eps) / (d eps : C : d eps) of the last update: the
  /// network stiffness C is the affine, unrelaxed response; relaxation and sliding make the
  /// packing softer, by a factor that this ratio measures along the actual increment.
  double                    committed_alpha_ = 1.0, trial_alpha_ = 1.0;
  double                    committed_wall_ = 0.0, trial_wall_ = 0.0;
};

/// Cost record of every DEM update on this process (serial per rank): wall time [s] and DEM
/// steps of each update() call, for the summary's cost figures.
struct DemUpdateStats
{
  std::vector<double> wall_s;
  std::vector<double> steps;
};
DemUpdateStats &dem_update_stats();

/// Conversions between the DEM engine's Eigen types and deal.II tensors.
dem::Mat3 to_eigen(const fem::Tensor<2, 3> &t);
fem::SymmetricTensor<2, 3> to_symmetric_tensor(const dem::Mat3 &m);
/// Voigt (xx yy zz yz xz xy, tensor shear strains) to a minor-symmetric 4th-order tensor.
fem::SymmetricTensor<4, 3> to_symmetric_tensor(const dem::Mat6 &c);
} // namespace meniscus::coupling
