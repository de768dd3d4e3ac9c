// FEM scaling: assembly and linear-solve wall time per Newton iteration of an elastoplastic
// plane-strain biaxial test (Q1, Drucker-Prager, CG + AMG) at ~1e4, ~1e5 and ~1e6 dofs, on every rank of
// the launch (mpiexec -np 2) and on rank 0 alone.
//   mpiexec -np 2 bench_fem_scaling [output.json]   (default benchmarks/results/fem_scaling.json)
#include <deal.II/base/mpi.h>

#include <cmath>
#include <fstream>
#include <iostream>
#include <sstream>

#include "benchmarks/output_argument.h"
#include "fem/atomic_file.h"
#include "fem/boundary_problems.h"
#include "fem/materials.h"

using namespace meniscus::fem;

namespace
{
struct Timing
{
  unsigned int ranks = 0;
  double       dofs = 0, assembly_per_iteration = 0, solve_per_iteration = 0;
  unsigned int newton_iterations = 0;
};

Timing measure(MPI_Comm comm, unsigned int cells_across)
{
  CompressionTestParameters p;
  p.cells_across       = cells_across;
  p.cells_high         = 2 * cells_across;
  p.refinements        = 0;
  p.confining_pressure = 1e5;
  p.final_axial_strain = 0.01;
  DruckerPragerParameters m;
  m.youngs_modulus = 5e7, m.cohesion = 2e4, m.friction_angle = m.dilatancy_angle = 30 * M_PI / 180;
  auto bvp = compression_test<2>(p, [m](const dealii::Point<2> &) { return std::make_unique<DruckerPragerMaterial>(m); });
  bvp.end_time = 1.5; // confining stage (1 step) and one step of axial loading into plastic flow
  LoadStepping s;
  s.initial_step = s.maximum_step = 1.0;
  s.growth_factor = 1.0;
  LinearSolverSettings ls;
  ls.type               = LinearSolverSettings::Type::cg_amg;
  ls.relative_tolerance = 1e-8;
  OutputSettings o;
  o.verbose = false;
  QuasiStaticProblem<2> problem(comm, bvp, {1, 2}, {}, s, ls, o);
  problem.run();
  unsigned int solves = 0, assemblies = 0;
  for (const auto &r : problem.residual_history())
    solves += r.size(), assemblies += r.size() + 1;
  const auto t = problem.timer().get_summary_data(dealii::TimerOutput::total_wall_time);
  Timing     out;
  out.ranks                  = dealii::Utilities::MPI::n_mpi_processes(comm);
  out.dofs                   = problem.n_dofs();
  out.newton_iterations      = solves;
  out.assembly_per_iteration = t.at("assembly: tangent and residual") / assemblies;
  out.solve_per_iteration    = t.at("linear solve") / solves;
  return out;
}
} // namespace

int main(int argc, char **argv)
{
  dealii::Utilities::MPI::MPI_InitFinalize mpi(argc, argv, 1);
  const bool        root = dealii::Utilities::MPI::this_mpi_process(MPI_COMM_WORLD) == 0;
  if (argc > 1 && !meniscus::bench::output_argument_ok(argv[0], argv[1], "[OUT.json]"))
    return 2;
  const std::string file = argc > 1 ? argv[1] : "benchmarks/results/fem_scaling.json";
  MPI_Comm          alone;
  MPI_Comm_split(MPI_COMM_WORLD, root ? 0 : MPI_UNDEFINED, 0, &alone);
  std::vector<Timing> timings;
  // 2 (n + 1)(2n + 1) dofs: n = 50 -> 1.0e4, n = 158 -> 1.0e5.
  for (const unsigned int n : {50u, 158u, 500u})
    {
      if (root)
        timings.push_back(measure(alone, n));
      MPI_Barrier(MPI_COMM_WORLD);
      if (dealii::Utilities::MPI::n_mpi_processes(MPI_COMM_WORLD) > 1)
        {
          const Timing t = measure(MPI_COMM_WORLD, n);
          if (root)
            timings.push_back(t);
        }
    }
  if (root)
    {
      std::ostringstream json;
      json << "{\n  \"benchmark\": \"fem_scaling\",\n  \"problem\": \"plane-strain biaxial, Q1, 2x2 Gauss, "
              "Drucker-Prager (associated), one plastic step, CG + ML AMG (rel. tol. 1e-8)\",\n  \"runs\": [\n";
      for (std::size_t k = 0; k < timings.size(); ++k)
        {
          const auto &t = timings[k];
          std::cout << t.ranks << " rank(s), " << t.dofs << " dofs: assembly " << t.assembly_per_iteration
                    << " s, solve " << t.solve_per_iteration << " s per Newton iteration (" << t.newton_iterations
                    << " iterations)\n";
          json << "    {\"ranks\": " << t.ranks << ", \"dofs\": " << t.dofs << ", \"newton_iterations\": "
               << t.newton_iterations << ", \"assembly_s_per_iteration\": " << t.assembly_per_iteration
               << ", \"solve_s_per_iteration\": " << t.solve_per_iteration << "}" << (k + 1 < timings.size() ? "," : "")
               << "\n";
        }
      json << "  ]\n}\n";
      write_file_atomically(file, json.str());
      std::cout << "wrote " << file << '\n';
    }
  if (alone != MPI_COMM_NULL)
    MPI_Comm_free(&alone);
  return 0;
}
