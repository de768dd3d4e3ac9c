// The boundary-value problems of the bvp command: geometry, supports, load program, history.
// Axes: x horizontal, the last coordinate (y in 2D, z in 3D) vertical and up.
#pragma once

#include <string>
#include <vector>

#include "fem/quasi_static_problem.h"

namespace meniscus::fem
{
/// Boundary ids set on generated meshes; a Gmsh file must tag its physical lines/surfaces the
/// same way.
namespace boundary
{
constexpr boundary_id left = 0, right = 1, bottom = 2, top = 3, front = 4, back = 5, footing = 6;
}

/// Plane-strain biaxial (dim 2) or triaxial (dim 3) compression between smooth platens.
/// By symmetry, half (2D) or a quarter (3D, square section) of the specimen is modelled:
/// x = 0 (and y = 0 in 3D) are symmetry planes. With `full_specimen` the whole section
/// [0, B] (x [0, B] in 3D) is meshed instead, every lateral face carries the pressure, and the
/// rigid sliding on the smooth bottom platen is removed by holding u_x (and u_y in 3D) at the
/// bottom nodes on the centre line x = B/2 (y = B/2): the sample may then deform
/// non-symmetrically (an inclined shear band), which the half model forbids. Load program: t in [0, 1] ramps the confining
/// pressure on the lateral faces, t in [1, 2] moves the top platen down to the final axial strain
/// at constant confining pressure.
struct CompressionTestParameters
{
  double       width              = 0.05;  ///< full specimen width B [m]
  double       height             = 0.1;   ///< specimen height H [m]
  unsigned int cells_across       = 4;     ///< cells over B/2 (over B if full_specimen) before refinement
  unsigned int cells_high         = 8;     ///< cells over H before refinement
  unsigned int refinements        = 1;     ///< global refinements
  double       confining_pressure = 1e5;   ///< lateral pressure [Pa], compression positive
  double       final_axial_strain = 0.05;  ///< platen displacement / H at the end [-], compression positive
  std::string  mesh_file;                  ///< Gmsh .msh instead of the generated mesh (ids above)
  bool         full_specimen      = false; ///< mesh the whole section, no symmetry planes
};

/// Rigid strip footing on a soil layer (plane strain), half model (x = 0 is the symmetry plane).
/// Load program: t in [0, 1] ramps gravity in with the footing free, t in [1, 2] pushes the
/// footing down (smooth or rough) from where gravity left it, to the final settlement.
struct FootingParameters
{
  double       footing_width     = 2.0;   ///< full width B [m]
  double       domain_half_width = 10.0;  ///< L [m], from the symmetry plane to the far side
  double       depth             = 10.0;  ///< layer depth D [m] (rough rigid base below)
  unsigned int cells_under_footing = 4;   ///< cells over B/2 before refinement (sets the grading)
  double       grading           = 1.25;  ///< growth ratio of cell size away from the footing [-]
  unsigned int refinements       = 0;
  double       final_settlement  = 0.1;   ///< [m]
  bool         rough             = false; ///< also hold the horizontal displacement under the footing
  double       density           = 0.0;   ///< rho [kg/m^3]; 0: weightless
  double       gravity           = 9.81;  ///< g [m/s^2]
  std::string  mesh_file;
};

/// Vertical cut of height H on a rough rigid base at toe level (plane strain): the face x = 0 is
/// free, x = L rolls, the base is fixed. Load program: body force rho g t for t in [0, end], i.e.
/// gravity ramped in (t = 1 is the real weight) and increased until collapse; the last converged
/// t gives the critical unit weight gamma_c = rho g t. A surcharge q acts on the top from t = 0.
struct VerticalCutParameters
{
  double       height         = 10.0;  ///< H [m]
  double       length         = 20.0;  ///< L [m] behind the face
  unsigned int cells_high     = 8;
  unsigned int cells_long     = 16;
  unsigned int refinements    = 0;
  double       density        = 2000;  ///< rho [kg/m^3]
  double       gravity        = 9.81;  ///< g [m/s^2]
  double       maximum_factor = 3.0;   ///< largest gravity multiplier tried [-]
  double       surcharge      = 0.0;   ///< q on the top surface [Pa]
  std::string  mesh_file;
};

template <int dim>
BoundaryValueProblem<dim> compression_test(const CompressionTestParameters &p, MaterialFactory<dim> material);
BoundaryValueProblem<2>   strip_footing(const FootingParameters &p, MaterialFactory<2> material);
BoundaryValueProblem<2>   vertical_cut(const VerticalCutParameters &p, MaterialFactory<2> material);

/// History columns (header names carry units and the sign convention) and one row.
std::vector<std::string> compression_history_header();
template <int dim>
std::vector<double> compression_history_row(const QuasiStaticProblem<dim> &problem,
                                            const CompressionTestParameters &p, double t);
std::vector<std::string> footing_history_header();
std::vector<double> footing_history_row(const QuasiStaticProblem<2> &problem, const FootingParameters &p, double t);
std::vector<std::string> cut_history_header();
std::vector<double> cut_history_row(const QuasiStaticProblem<2> &problem, const VerticalCutParameters &p, double t);

/// Cell sizes that start at `first` and grow by `ratio` until they fill `length` exactly [m].
std::vector<double> graded_steps(double first, double ratio, double length);
} // namespace meniscus::fem
