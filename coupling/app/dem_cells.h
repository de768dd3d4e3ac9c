// The `DEM cells` subsection of `meniscus bvp`: the packing library every Gauss point draws its
// periodic cell from, the grains' material, the water-content field and the homogenisation
// settings. Turned into a material factory for the finite-element problem.
#pragma once

#include <deal.II/base/function_parser.h>
#include <deal.II/base/parameter_handler.h>
#include <deal.II/base/point.h>

#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <tuple>
#include <vector>

#include "coupling/dem_material_point.h"
#include "dem/program.h"

namespace meniscus::app
{
struct DemCells
{
  std::vector<dem::PeriodicCell> library;     ///< prepared packings (dry)
  std::shared_ptr<coupling::DemPointSettings> settings;
  std::string water_expression = "0";         ///< w(x, y, z, t) [-]
  /// Pseudo-times at which the factory checks 0 <= w <= 1 at each new point (the bvp command
  /// sets them over its load program, set_check_times); empty: t = 0 only.
  std::vector<double> check_times;
  /// True if the water-content expression depends on the pseudo-time t (wetting or drying
  /// stages); found once, by parse_dem_cells and again by set_check_times.
  bool water_follows_time = false;
  void set_check_times(std::vector<double> times);
  /// w(x, t) [-].
  double water_content(const dealii::Point<3> &x, double t) const;
  double      preparation_pressure = 0.0;     ///< [Pa], compression positive
  /// Initial mean pressure of the cell at x [Pa], compression positive, reached from the
  /// library packing (prepared at preparation_pressure) by an isotropic stress-controlled
  /// relaxation: a geostatic initial state. Empty: preparation_pressure everywhere.
  std::function<double(const dealii::Point<3> &)> initial_pressure;
  /// Bulk density of the library's packings, grain density times solid fraction (their mean)
  /// [kg/m^3]: the weight of a DEM soil.
  double bulk_density() const;
  dem::Stage  initial_stage;                  ///< brings a cell to its initial state (water, pressure)
  /// Cells brought to (packing, water content, pressure), reused by points that share them.
  std::map<std::tuple<std::size_t, double, double>, dem::PeriodicCell> initial_states;
  std::shared_ptr<dealii::FunctionParser<3>> water; ///< the parsed expression (serial use per rank)
};

void declare_dem_cells(dealii::ParameterHandler &prm);
/// Reads the subsection and prepares the packing library (every rank prepares the same,
/// deterministic packings, so no communication is needed). Throws dem::InputError.
std::shared_ptr<DemCells> parse_dem_cells(dealii::ParameterHandler &prm);

/// The material factory: the packing is chosen from the Gauss point's position (a hash, so
/// independent of the rank and of the order of creation), wetted at w(x, 0) by the paper's global
/// rule and relaxed at its initial pressure (the preparation pressure unless initial_pressure is
/// set), then copied into the point. A cell that does not reach that state within the
/// relaxation's step limit is an error (dem::RunError naming the point). If w depends on t,
/// the point follows w(x, t) along the load program (DemMaterialPoint::set_time).
template <int dim>
std::function<std::unique_ptr<fem::MaterialPoint>(const dealii::Point<dim> &)>
dem_material_factory(std::shared_ptr<DemCells> cells);
} // namespace meniscus::app
