#include "fem/boundary_problems.h"
#include "fem/user_message.h"

#include <deal.II/grid/grid_generator.h>
#include <deal.II/grid/grid_in.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <stdexcept>

namespace meniscus::fem
{
namespace
{
/// Sets the ids of the faces of a box-shaped coarse mesh from their position.
template <int dim>
void color_box(dealii::Triangulation<dim> &tria, const Point<dim> &lo, const Point<dim> &hi,
               double footing_half_width = -1)
{
  const double tol = 1e-9 * (hi - lo).norm();
  for (const auto &cell : tria.active_cell_iterators())
    for (const auto f : cell->face_indices())
      if (cell->face(f)->at_boundary())
        {
          const auto   c = cell->face(f)->center();
          const double v = c[dim - 1];
          auto         id = boundary::left;
          if (std::abs(c[0] - lo[0]) < tol)
            id = boundary::left;
          else if (std::abs(c[0] - hi[0]) < tol)
            id = boundary::right;
          else if (std::abs(v - lo[dim - 1]) < tol)
            id = boundary::bottom;
          else if (std::abs(v - hi[dim - 1]) < tol)
            id = c[0] < footing_half_width ? boundary::footing : boundary::top;
          else if (dim == 3 && std::abs(c[1] - lo[1]) < tol)
            id = boundary::front;
          else if (dim == 3 && std::abs(c[1] - hi[1]) < tol)
            id = boundary::back;
          cell->face(f)->set_boundary_id(id);
        }
}

template <int dim>
void read_mesh(dealii::Triangulation<dim> &tria, const std::string &file)
{
  std::ifstream in(file);
  if (!in)
    throw std::invalid_argument("mesh file = '" + file + "' cannot be opened");
  dealii::GridIn<dim> grid_in;
  grid_in.attach_triangulation(tria);
  try
    {
      grid_in.read_msh(in);
    }
  catch (const std::exception &e)
    {
      throw std::invalid_argument("mesh file = '" + file + "' is not a Gmsh mesh this reader accepts: " +
                                  user_message(e));
    }
}

template <int dim>
Tensor<1, dim> unit(unsigned int c, double v)
{
  Tensor<1, dim> t;
  t[c] = v;
  return t;
}

double ramp(double t, double t0, double t1)
{
  return std::clamp((t - t0) / (t1 - t0), 0.0, 1.0);
}
} // namespace

std::vector<double> graded_steps(double first, double ratio, double length)
{
  std::vector<double> steps;
  double              sum = 0, h = first;
  while (sum + h < length * (1 - 1e-9))
    {
      steps.push_back(h);
      sum += h;
      h *= ratio;
    }
  // Merge the remainder into the last cell unless it is big enough to stand alone.
  const double rest = length - sum;
  if (steps.empty() || rest > 0.5 * steps.back())
    steps.push_back(rest);
  else
    steps.back() += rest;
  return steps;
}

template <int dim>
BoundaryValueProblem<dim> compression_test(const CompressionTestParameters &p, MaterialFactory<dim> material)
{
  BoundaryValueProblem<dim> bvp;
  bvp.name      = dim == 2 ? "plane-strain biaxial compression" : "triaxial compression";
  bvp.material  = std::move(material);
  bvp.end_time  = 2.0;
  const double section = p.full_specimen ? p.width : p.width / 2; // meshed width [m]
  bvp.make_mesh = [p, section](dealii::parallel::distributed::Triangulation<dim> &tria) {
    if (!p.mesh_file.empty())
      read_mesh(tria, p.mesh_file);
    else
      {
        Point<dim>                lo, hi;
        std::vector<unsigned int> reps(dim, p.cells_across);
        for (unsigned int d = 0; d + 1 < dim; ++d)
          hi[d] = section;
        hi[dim - 1]   = p.height;
        reps[dim - 1] = p.cells_high;
        dealii::GridGenerator::subdivided_hyper_rectangle(tria, reps, lo, hi);
        color_box(tria, lo, hi);
      }
    tria.refine_global(p.refinements);
  };
  const unsigned int v    = dim - 1;
  const auto         zero = [](const Point<dim> &, double) { return 0.0; };
  auto pressure = [p](const Point<dim> &, const Tensor<1, dim> &n, double t) {
    return -p.confining_pressure * ramp(t, 0, 1) * n;
  };
  if (p.full_specimen)
    {
      // Centre-line supports on the bottom platen: a node set of measure zero, so the platen
      // stays smooth; the tolerance is far below any element size.
      const double tol = 1e-9 * p.width;
      for (unsigned int d = 0; d + 1 < dim; ++d)
        {
          DisplacementCondition<dim> centre{boundary::bottom, d, zero};
          centre.where = [d, tol, c = p.width / 2](const Point<dim> &x) { return std::abs(x[d] - c) < tol; };
          bvp.displacements.push_back(centre);
        }
      bvp.tractions.push_back({boundary::left, pressure});
      if (dim == 3)
        bvp.tractions.push_back({boundary::front, pressure});
    }
  else
    {
      bvp.displacements.push_back({boundary::left, 0, zero});
      if (dim == 3)
        bvp.displacements.push_back({boundary::front, 1, zero});
    }
  bvp.displacements.push_back({boundary::bottom, v, zero});
  bvp.displacements.push_back({boundary::top, v, [p](const Point<dim> &, double t) {
                                 return -p.final_axial_strain * p.height * ramp(t, 1, 2);
                               }});
  bvp.tractions.push_back({boundary::right, pressure});
  if (dim == 3)
    bvp.tractions.push_back({boundary::back, pressure});
  bvp.stage_corners = {1.0}; // confinement, then compression
  return bvp;
}

BoundaryValueProblem<2> strip_footing(const FootingParameters &p, MaterialFactory<2> material)
{
  BoundaryValueProblem<2> bvp;
  bvp.name      = "strip footing";
  bvp.material  = std::move(material);
  bvp.end_time  = 2.0;
  bvp.make_mesh = [p](dealii::parallel::distributed::Triangulation<2> &tria) {
    if (!p.mesh_file.empty())
      read_mesh(tria, p.mesh_file);
    else
      {
        const double        b = p.footing_width / 2, h = b / p.cells_under_footing;
        std::vector<double> x(p.cells_under_footing, h);
        for (const double s : graded_steps(h, p.grading, p.domain_half_width - b))
          x.push_back(s);
        std::vector<double> y = graded_steps(h, p.grading, p.depth);
        std::reverse(y.begin(), y.end());
        const Point<2> lo(0, 0), hi(p.domain_half_width, p.depth);
        dealii::GridGenerator::subdivided_hyper_rectangle(tria, {x, y}, lo, hi);
        color_box(tria, lo, hi, b);
      }
    tria.refine_global(p.refinements);
  };
  const auto zero = [](const Point<2> &, double) { return 0.0; };
  bvp.displacements.push_back({boundary::left, 0, zero});
  bvp.displacements.push_back({boundary::right, 0, zero});
  bvp.displacements.push_back({boundary::bottom, 0, zero});
  bvp.displacements.push_back({boundary::bottom, 1, zero});
  DisplacementCondition<2> push{boundary::footing, 1,
                                [p](const Point<2> &, double t) { return -p.final_settlement * ramp(t, 1, 2); }};
  push.active_after = 1.0;
  bvp.displacements.push_back(push);
  if (p.rough)
    {
      DisplacementCondition<2> hold{boundary::footing, 0, zero};
      hold.active_after = 1.0;
      bvp.displacements.push_back(hold);
    }
  if (p.density > 0)
    bvp.body_force = [p](const Point<2> &, double t) { return unit<2>(1, -p.density * p.gravity * ramp(t, 0, 1)); };
  bvp.stage_corners = {1.0}; // gravity, then the footing
  return bvp;
}

BoundaryValueProblem<2> vertical_cut(const VerticalCutParameters &p, MaterialFactory<2> material)
{
  BoundaryValueProblem<2> bvp;
  bvp.name      = "vertical cut";
  bvp.material  = std::move(material);
  bvp.end_time  = p.maximum_factor;
  bvp.make_mesh = [p](dealii::parallel::distributed::Triangulation<2> &tria) {
    if (!p.mesh_file.empty())
      read_mesh(tria, p.mesh_file);
    else
      {
        const Point<2> lo(0, 0), hi(p.length, p.height);
        dealii::GridGenerator::subdivided_hyper_rectangle(tria, {p.cells_long, p.cells_high}, lo, hi);
        color_box(tria, lo, hi);
      }
    tria.refine_global(p.refinements);
  };
  const auto zero = [](const Point<2> &, double) { return 0.0; };
  bvp.displacements.push_back({boundary::right, 0, zero});
  bvp.displacements.push_back({boundary::bottom, 0, zero});
  bvp.displacements.push_back({boundary::bottom, 1, zero});
  bvp.body_force = [p](const Point<2> &, double t) { return unit<2>(1, -p.density * p.gravity * t); };
  if (p.surcharge > 0)
    bvp.tractions.push_back(
      {boundary::top, [q = p.surcharge](const Point<2> &, const Tensor<1, 2> &n, double) { return -q * n; }});
  return bvp;
}

std::vector<std::string> compression_history_header()
{
  return {"pseudo_time [-]", "axial_strain [-]", "axial_stress [Pa]", "lateral_stress [Pa]",
          "volumetric_strain [-]", "deviator_stress [Pa]"};
}

template <int dim>
std::vector<double> compression_history_row(const QuasiStaticProblem<dim> &problem,
                                            const CompressionTestParameters &p, double t)
{
  // Soil-mechanics signs in the history: compression positive (strains and stresses).
  const double side   = p.full_specimen ? p.width : p.width / 2;
  const double area   = dim == 2 ? side : side * side;
  const auto   R      = problem.reaction(boundary::top);
  const double axial  = -R[dim - 1] / area; // the platen pushes down on the body: R_v < 0
  const auto   strain = problem.average_strain();
  const auto   stress = problem.average_stress();
  const double lateral = -stress[0][0];
  const double ev      = -(strain[0][0] + strain[1][1] + strain[2][2]);
  return {t, p.final_axial_strain * std::clamp(t - 1, 0.0, 1.0), axial, lateral, ev, axial - lateral};
}

std::vector<std::string> footing_history_header()
{
  return {"pseudo_time [-]", "settlement [m]", "footing_pressure [Pa]", "footing_force [N/m]"};
}

std::vector<double> footing_history_row(const QuasiStaticProblem<2> &problem, const FootingParameters &p, double t)
{
  const double R = -problem.reaction(boundary::footing)[1]; // the footing pushes down: R_y < 0
  return {t, p.final_settlement * std::clamp(t - 1, 0.0, 1.0), R / (p.footing_width / 2) + 0.0, 2 * R + 0.0};
}

std::vector<std::string> cut_history_header()
{
  return {"gravity_factor [-]", "unit_weight [N/m^3]", "face_max_horizontal_displacement [m]"};
}

std::vector<double> cut_history_row(const QuasiStaticProblem<2> &problem, const VerticalCutParameters &p, double t)
{
  return {t, p.density * p.gravity * t, problem.max_abs_displacement(boundary::left, 0)};
}

template BoundaryValueProblem<2> compression_test<2>(const CompressionTestParameters &, MaterialFactory<2>);
template BoundaryValueProblem<3> compression_test<3>(const CompressionTestParameters &, MaterialFactory<3>);
template std::vector<double> compression_history_row<2>(const QuasiStaticProblem<2> &, const CompressionTestParameters &, double);
template std::vector<double> compression_history_row<3>(const QuasiStaticProblem<3> &, const CompressionTestParameters &, double);
} // namespace meniscus::fem
