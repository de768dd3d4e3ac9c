// Parameter-file sections of the DEM engine, shared by `rve`, `shear-box` and `bvp` (DEM
// material points). One declare/parse pair per subsection.
#pragma once

#include <deal.II/base/parameter_handler.h>

#include <string>

#include "dem/program.h"

namespace meniscus::app
{
/// subsection Material: grain density, contact laws and capillary parameters.
void          declare_dem_material(dealii::ParameterHandler &prm);
dem::Material parse_dem_material(dealii::ParameterHandler &prm);
/// The 'water rule' entry of subsection Material.
dem::WaterRule parse_water_rule(dealii::ParameterHandler &prm);

/// subsection Numerics: time step factor and its override, Verlet skin, kinetic stress.
void declare_dem_numerics(dealii::ParameterHandler &prm);
void parse_dem_numerics(dealii::ParameterHandler &prm, dem::PeriodicCell &cell, dem::Program &program);

/// subsection Packing: the preparation stage (random gas + isotropic compression, or a file).
void       declare_packing(dealii::ParameterHandler &prm);
dem::Stage parse_packing(dealii::ParameterHandler &prm);

/// End of the pendular regime, w = m_w / m_s [-]: physics notes §3 ("the pendular regime ends
/// around w = 5 %"). Above it bridges merge into funicular clusters, which the pairwise bridge
/// law (seed paper eq. 3, 4) does not describe.
constexpr double pendular_limit = 0.05;
/// The warning for a water content beyond the pendular regime (empty when w is within it);
/// `where` names the entry, e.g. "subsection 'Material', water content".
std::string pendular_warning(double w, const std::string &where);

/// Entries of the equilibrium criterion, declared in the current subsection.
void                declare_relax_criterion(dealii::ParameterHandler &prm);
dem::RelaxCriterion parse_relax_criterion(dealii::ParameterHandler &prm);
} // namespace meniscus::app
