// Parameter-file sections of the DEM engine, shared by `rve`, `shear-box` and `bvp` (DEM
// material points). One declare/parse pair per subsection.
#pragma once

#include <deal.II/base/parameter_handler.h>

#include "dem/program.h"

namespace meniscus::app
{
/// subsection Material: grain density, contact laws and capillary parameters.
void          declare_dem_material(dealii::ParameterHandler &prm);
dem::Material parse_dem_material(dealii::ParameterHandler &prm);

/// subsection Numerics: time step factor and its override, Verlet skin, kinetic stress.
void declare_dem_numerics(dealii::ParameterHandler &prm);
void parse_dem_numerics(dealii::ParameterHandler &prm, dem::PeriodicCell &cell, dem::Program &program);

/// subsection Packing: the preparation stage (random gas + isotropic compression, or a file).
void       declare_packing(dealii::ParameterHandler &prm);
dem::Stage parse_packing(dealii::ParameterHandler &prm);

/// Entries of the equilibrium criterion, declared in the current subsection.
void                declare_relax_criterion(dealii::ParameterHandler &prm);
dem::RelaxCriterion parse_relax_criterion(dealii::ParameterHandler &prm);
} // namespace meniscus::app
