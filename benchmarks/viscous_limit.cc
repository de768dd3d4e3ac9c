// Stability of the viscous friction of eq. 2 integrated explicitly: jammed packings at rest
// (p = 1 kPa, k_n = 1e4 N/m, diameters uniform in [1, 2] mm, mu = 0.4, gamma_t = 0.5 N s/m),
// run at time steps that give S = 7 gamma_t dt / m_min from 0.5 (the limit the engine enforces,
// law::viscous_friction_time_step_limit) to 3, for the same physical time. Reported: the share
// of the contacts at the Coulomb cap and the unbalanced force ratio at the end; a stable
// integration keeps a packing at rest at rest (no contact at the cap), an unstable one makes
// the contacts chatter at the cap. Not a speed benchmark: the figures behind the limit.
// Usage: bench_viscous_limit OUT.json
#include <algorithm>
#include <cstdio>
#include <vector>

#include "benchmarks/output_argument.h"
#include "dem/io.h"
#include "dem/program.h"

using namespace meniscus;
using namespace meniscus::dem;

int main(int argc, char **argv)
{
  if (argc != 2 || !bench::output_argument_ok(argv[0], argv[1], "OUT.json"))
    return 2;
  constexpr double gamma_t = 0.5;
  std::vector<io::Json> rows;
  std::printf("%7s %6s %12s %22s %22s\n", "grains", "S", "dt factor", "contacts at the cap", "unbalanced force ratio");
  for (std::size_t n : {150, 400})
    {
      PeriodicCell c;
      PrepareSpec  spec;
      spec.n_grains        = n;
      spec.seed            = 7;
      spec.target_pressure = 1e3;
      RelaxCriterion relax;
      relax.ufr_tolerance = 0.02;
      run_preparation(c, spec, 0.7, relax);
      c.L.setZero();
      c.local_damping                 = 0.0;
      c.material.friction             = 0.4;
      c.material.tangential_law       = TangentialLaw::viscous_coulomb;
      c.material.tangential_viscosity = gamma_t;
      const double s_per_factor = 7.0 * gamma_t * c.critical_time_step() / c.grains.min_mass();
      for (double S : {0.5, 0.75, 1.0, 1.2, 1.5, 3.0})
        {
          PeriodicCell a      = c;
          const double factor = S / s_per_factor;
          a.set_time_step_factor(factor, /*force=*/true);
          a.run(static_cast<std::int64_t>(2000.0 / factor));
          const double share = double(a.n_sliding()) / std::max<std::int64_t>(a.n_contacts(), 1);
          std::printf("%7zu %6.2f %12.4f %22.4f %22.3g\n", n, S, factor, share, a.unbalanced_force_ratio());
          io::Json j;
          j.set("n_grains", static_cast<long>(n));
          j.set("S", S);
          j.set("time_step_factor", factor);
          j.set("share_of_contacts_at_the_cap", share);
          j.set("unbalanced_force_ratio", a.unbalanced_force_ratio());
          rows.push_back(j);
        }
    }
  io::Json out;
  out.set("benchmark", "viscous_limit");
  out.set("scene", "jammed periodic packings at rest, p = 1 kPa, k_n = 1e4 N/m, D in [1,2] mm, mu = 0.4, "
                   "viscous Coulomb friction gamma_t = 0.5 N s/m, the same physical time at every S");
  out.set("limit", "S = 7 gamma_t dt / m_min <= 0.5 (law::viscous_friction_time_step_limit)");
  out.set("results", rows);
  bench::write_results(argv[1], out);
  return 0;
}
