// Output of the quasi-static problem: the mesh VTU (cell averages of the quadrature points),
// the VTU of the quadrature points themselves (each with its own values), and snapshots of the
// internal state of the materials at chosen points. Explicitly instantiated here for dim = 2
// and 3; the rest of the class is in quasi_static_problem_{2,3}d.cc.
#include <deal.II/base/data_out_base.h>
#include <deal.II/base/mpi.h>
#include <deal.II/base/utilities.h>
#include <deal.II/fe/fe_values.h>
#include <deal.II/numerics/data_out.h>

#include <algorithm>
#include <limits>
#include <sstream>
#include <tuple>

#include "fem/atomic_file.h"
#include "fem/quasi_static_problem.h"

namespace meniscus::fem
{
namespace
{
// Units live in the documentation; VTK names stay plain identifiers.
std::string vtk_name(const std::string &s)
{
  return s.substr(0, s.find(' '));
}

const char        *component_names[6] = {"xx", "yy", "zz", "xy", "xz", "yz"};
const unsigned int component_index[6][2] = {{0, 0}, {1, 1}, {2, 2}, {0, 1}, {0, 2}, {1, 2}};

/// Points as zero-dimensional patches, written by deal.II's VTU writers (one vertex each).
template <int dim>
class PointCloud : public dealii::DataOutInterface<0, dim>
{
public:
  using Range = std::tuple<unsigned int, unsigned int, std::string,
                           dealii::DataComponentInterpretation::DataComponentInterpretation>;
  std::vector<dealii::DataOutBase::Patch<0, dim>> patches;
  std::vector<std::string>                        names;
  std::vector<Range>                              vectors;

private:
  const std::vector<dealii::DataOutBase::Patch<0, dim>> &get_patches() const override { return patches; }
  std::vector<std::string> get_dataset_names() const override { return names; }
  std::vector<Range>       get_nonscalar_data_ranges() const override { return vectors; }
};

/// Writes this rank's piece of `out` to <directory>/<stem>[.<rank>].vtu; rank 0 writes the PVTU
/// that lists the pieces (parallel runs), appends the record at `time` to `records` and rewrites
/// <directory>/<pvd>.pvd. Every file is written atomically, and no rank returns before every
/// piece exists (a PVTU must not point to a missing file).
template <class Writer>
void write_record(const Writer &out, MPI_Comm comm, double time, const std::string &directory,
                  const std::string &stem, const std::string &pvd,
                  std::vector<std::pair<double, std::string>> &records)
{
  using dealii::Utilities::int_to_string;
  const unsigned int n_ranks = dealii::Utilities::MPI::n_mpi_processes(comm);
  const unsigned int me      = dealii::Utilities::MPI::this_mpi_process(comm);
  const auto piece = [&](unsigned int r) { return n_ranks == 1 ? stem + ".vtu" : stem + "." + int_to_string(r, 4) + ".vtu"; };
  {
    std::ostringstream os;
    out.write_vtu(os);
    write_file_atomically(directory + "/" + piece(me), os.str());
  }
  std::string record = piece(me);
  if (n_ranks > 1)
    {
      record = stem + ".pvtu";
      if (me == 0)
        {
          std::vector<std::string> pieces;
          for (unsigned int r = 0; r < n_ranks; ++r)
            pieces.push_back(piece(r));
          std::ostringstream os;
          out.write_pvtu_record(os, pieces);
          write_file_atomically(directory + "/" + record, os.str());
        }
    }
  records.emplace_back(time, record);
  if (me == 0)
    {
      std::ostringstream os;
      dealii::DataOutBase::write_pvd_record(os, records);
      write_file_atomically(directory + "/" + pvd + ".pvd", os.str());
    }
  MPI_Barrier(comm);
}
} // namespace

template <int dim>
void QuasiStaticProblem<dim>::write_output(unsigned int step)
{
  dealii::TimerOutput::Scope scope(timer_, "output");
  using namespace dealii;
  DataOut<dim> data_out;
  data_out.attach_dof_handler(dof_handler_);
  std::vector<DataComponentInterpretation::DataComponentInterpretation> interpretation(
    dim, DataComponentInterpretation::component_is_part_of_vector);
  data_out.add_data_vector(solution_, std::vector<std::string>(dim, "displacement_m"),
                           DataOut<dim>::type_dof_data, interpretation);

  // Cell averages over the quadrature points; stress tension positive [Pa], strain [-].
  const unsigned int       n_cells = triangulation_.n_active_cells();
  const unsigned int       n_comp  = dim == 2 ? 4 : 6;
  const auto               field_names = material_field_names();
  std::vector<Vector<float>> stress(n_comp, Vector<float>(n_cells)), strain(n_comp, Vector<float>(n_cells)),
    fields(field_names.size(), Vector<float>(n_cells));
  Vector<float> rank(n_cells);
  for (const auto &cell : triangulation_.active_cell_iterators())
    if (cell->is_locally_owned())
      {
        const auto   data = qp_data_.get_data(cell);
        const auto   k    = cell->active_cell_index();
        const double w    = 1.0 / data.size();
        for (const auto &d : data)
          {
            const auto s = d->material->stress();
            for (unsigned int c = 0; c < n_comp; ++c)
              {
                stress[c][k] += w * s[component_index[c][0]][component_index[c][1]];
                strain[c][k] += w * d->committed_strain[component_index[c][0]][component_index[c][1]];
              }
            const auto v = d->material->field_values();
            for (unsigned int f = 0; f < fields.size() && f < v.size(); ++f)
              fields[f][k] += w * v[f];
          }
        rank[k] = Utilities::MPI::this_mpi_process(communicator_);
      }
  for (unsigned int c = 0; c < n_comp; ++c)
    {
      data_out.add_data_vector(stress[c], std::string("stress_") + component_names[c] + "_Pa_tension_positive",
                               DataOut<dim>::type_cell_data);
      data_out.add_data_vector(strain[c], std::string("strain_") + component_names[c], DataOut<dim>::type_cell_data);
    }
  for (unsigned int f = 0; f < fields.size(); ++f)
    data_out.add_data_vector(fields[f], vtk_name(field_names[f]), DataOut<dim>::type_cell_data);
  data_out.add_data_vector(rank, "mpi_rank", DataOut<dim>::type_cell_data);
  data_out.build_patches(fe_.degree);
  write_record(data_out, communicator_, time_, output_.directory,
               output_.base_name + "_" + Utilities::int_to_string(step, 5), output_.base_name, pvd_records_);
  if (output_.gauss_points)
    write_gauss_points(step);
}

template <int dim>
std::vector<std::string> QuasiStaticProblem<dim>::material_field_names() const
{
  // The same list at every point of the problem's material; a rank without cells asks none.
  for (const auto &cell : triangulation_.active_cell_iterators())
    if (cell->is_locally_owned())
      return qp_data_.get_data(cell)[0]->material->field_names();
  return {};
}

template <int dim>
void QuasiStaticProblem<dim>::write_gauss_points(unsigned int step)
{
  using namespace dealii;
  // Every quadrature point as a vertex at its reference position, with the displacement there
  // (ParaView's "Warp By Vector" moves them as it moves the mesh), its own stress (tension
  // positive [Pa]) and strain [-], the material's fields, and which cell and point it is.
  const unsigned int n_comp      = dim == 2 ? 4 : 6;
  const auto         field_names = material_field_names();
  PointCloud<dim>    cloud;
  for (int i = 0; i < dim; ++i)
    cloud.names.push_back("displacement_m");
  cloud.vectors.emplace_back(0, dim - 1, "displacement_m", DataComponentInterpretation::component_is_part_of_vector);
  for (unsigned int c = 0; c < n_comp; ++c)
    cloud.names.push_back(std::string("stress_") + component_names[c] + "_Pa_tension_positive");
  for (unsigned int c = 0; c < n_comp; ++c)
    cloud.names.push_back(std::string("strain_") + component_names[c]);
  for (const auto &f : field_names)
    cloud.names.push_back(vtk_name(f));
  for (const char *n : {"mpi_rank", "cell_index", "quadrature_point"})
    cloud.names.push_back(n);

  FEValues<dim> fe_values(fe_, quadrature_, update_quadrature_points | update_values);
  std::vector<Vector<double>> u(quadrature_.size(), Vector<double>(dim));
  const double me = Utilities::MPI::this_mpi_process(communicator_);
  for (const auto &cell : dof_handler_.active_cell_iterators())
    if (cell->is_locally_owned())
      {
        fe_values.reinit(cell);
        fe_values.get_function_values(solution_, u);
        const auto data = qp_data_.get_data(cell);
        for (unsigned int q = 0; q < quadrature_.size(); ++q)
          {
            DataOutBase::Patch<0, dim> patch;
            patch.vertices[0] = fe_values.quadrature_point(q);
            patch.patch_index = cloud.patches.size();
            patch.data.reinit(cloud.names.size(), 1);
            std::vector<double> values(u[q].begin(), u[q].end());
            const auto s = data[q]->material->stress();
            for (unsigned int c = 0; c < n_comp; ++c)
              values.push_back(s[component_index[c][0]][component_index[c][1]]);
            for (unsigned int c = 0; c < n_comp; ++c)
              values.push_back(data[q]->committed_strain[component_index[c][0]][component_index[c][1]]);
            const auto f = data[q]->material->field_values();
            values.insert(values.end(), f.begin(), f.end());
            values.resize(cloud.names.size() - 3, 0.0);
            values.push_back(me);
            values.push_back(cell->active_cell_index());
            values.push_back(q);
            for (unsigned int k = 0; k < values.size(); ++k)
              patch.data(k, 0) = static_cast<float>(values[k]);
            cloud.patches.push_back(std::move(patch));
          }
      }
  write_record(cloud, communicator_, time_, output_.directory,
               output_.base_name + "_gauss_points_" + Utilities::int_to_string(step, 5),
               output_.base_name + "_gauss_points", gauss_pvd_records_);
}

template <int dim>
void QuasiStaticProblem<dim>::write_snapshots(unsigned int step)
{
  using namespace dealii;
  const auto &steps = output_.snapshot_steps;
  if (output_.directory.empty() || output_.snapshot_points.empty() ||
      std::find(steps.begin(), steps.end(), step) == steps.end())
    return;
  dealii::TimerOutput::Scope scope(timer_, "output");
  FEValues<dim> fe_values(fe_, quadrature_, update_quadrature_points);
  const int     me = static_cast<int>(Utilities::MPI::this_mpi_process(communicator_));
  for (std::size_t k = 0; k < output_.snapshot_points.size(); ++k)
    {
      Point<dim> target;
      for (int i = 0; i < dim; ++i)
        target[i] = output_.snapshot_points[k][i];
      // The nearest quadrature point over all ranks; a tie goes to the lowest rank.
      struct
      {
        double distance;
        int    rank;
      } mine{std::numeric_limits<double>::max(), me}, best{};
      const MaterialPoint *nearest = nullptr;
      Point<dim>           position;
      for (const auto &cell : dof_handler_.active_cell_iterators())
        if (cell->is_locally_owned())
          {
            fe_values.reinit(cell);
            const auto data = qp_data_.get_data(cell);
            for (unsigned int q = 0; q < quadrature_.size(); ++q)
              if (const double d = fe_values.quadrature_point(q).distance(target); d < mine.distance)
                {
                  mine.distance = d;
                  nearest       = data[q]->material.get();
                  position      = fe_values.quadrature_point(q);
                }
          }
      MPI_Allreduce(&mine, &best, 1, MPI_DOUBLE_INT, MPI_MINLOC, communicator_);
      if (best.rank == me && nearest)
        {
          std::array<double, 3> x{{0.0, 0.0, 0.0}};
          for (int i = 0; i < dim; ++i)
            x[i] = position[i];
          nearest->write_snapshot(output_.directory + "/snapshot_" + Utilities::int_to_string(k, 2) + "_",
                                  "_" + Utilities::int_to_string(step, 5) + ".vtu", x);
        }
    }
  MPI_Barrier(communicator_);
}

template void QuasiStaticProblem<2>::write_output(unsigned int);
template void QuasiStaticProblem<3>::write_output(unsigned int);
template void QuasiStaticProblem<2>::write_snapshots(unsigned int);
template void QuasiStaticProblem<3>::write_snapshots(unsigned int);
} // namespace meniscus::fem
