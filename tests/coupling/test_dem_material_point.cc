// The DEM material point: trial/commit/rollback semantics, exact state transfer, tangent.
#include <gtest/gtest.h>

#include "coupling/dem_material_point.h"
#include "tests/dem/common.h"

using namespace meniscus;
using namespace meniscus::coupling;

namespace
{
std::shared_ptr<const DemPointSettings> settings()
{
  auto s = std::make_shared<DemPointSettings>();
  s->homogenization.relax.max_steps = 400;
  return s;
}

fem::Tensor<2, 3> compression(double e)
{
  fem::Tensor<2, 3> H;
  H[1][1] = -e; // plane strain: only in-plane components
  H[0][1] = 0.3 * e;
  return H;
}
} // namespace

TEST(DemMaterialPoint, UpdateRestartsFromCommittedState)
{
  DemMaterialPoint mp(settings(), dem::testing::loaded_packing());
  const auto r1 = mp.update(compression(1e-4));
  const auto r2 = mp.update(compression(1e-4)); // a second Newton iteration, same increment
  EXPECT_EQ((r1.stress - r2.stress).norm(), 0.0); // deterministic, from the same committed cell
  // compression along y makes sigma_yy more compressive (tension positive)
  EXPECT_LT(r1.stress[1][1], mp.committed_cell().stress()(1, 1));
  mp.rollback();
  const dem::Mat3 s0 = mp.committed_cell().stress();
  EXPECT_EQ((coupling::to_eigen(fem::Tensor<2, 3>(mp.stress())) - 0.5 * (s0 + s0.transpose())).norm(), 0.0);
  const double ezz_before = mp.committed_cell().strain(2, 2);
  mp.update(compression(1e-4));
  mp.commit();
  // after commit the committed cell is the accepted trial: same stress, no recomputation
  EXPECT_EQ((mp.stress() - r1.stress).norm(), 0.0);
  // the out-of-plane strain stayed zero
  EXPECT_EQ(mp.committed_cell().strain(2, 2), ezz_before);
}

TEST(DemMaterialPoint, PackUnpackIsExact)
{
  DemMaterialPoint a(settings(), dem::testing::loaded_packing());
  a.update(compression(2e-4));
  a.commit();
  std::vector<char> buffer;
  a.pack(buffer);
  DemMaterialPoint b(settings(), dem::testing::loaded_packing());
  std::size_t pos = 0;
  b.unpack(buffer, pos);
  EXPECT_EQ(pos, buffer.size());
  const auto ra = a.update(compression(1e-4));
  const auto rb = b.update(compression(1e-4));
  EXPECT_EQ((ra.stress - rb.stress).norm(), 0.0);
}

TEST(DemMaterialPoint, NetworkTangentPredictsSmallIncrements)
{
  // The network stiffness is the affine (unrelaxed) response: for an increment small enough
  // that no contact opens or slides, the stress change of the increment alone (before
  // relaxation) matches it to first order.
  auto s = std::make_shared<DemPointSettings>();
  s->homogenization.relax.max_steps = 0;
  DemMaterialPoint mp(s, dem::testing::loaded_packing());
  const dem::Mat6 C = dem::network_stiffness(mp.committed_cell());
  const double e = 2e-7;
  const auto r = mp.update(compression(e));
  const dem::Mat3 ds = coupling::to_eigen(fem::Tensor<2, 3>(r.stress)) - mp.committed_cell().stress();
  // predicted: C : sym(H)
  dem::Vec3 dummy;
  (void)dummy;
  Eigen::Matrix<double, 6, 1> eps;
  eps << 0, -e, 0, 0, 0, 0.15 * e; // tensor shear eps_xy = (H_xy + H_yx)/2
  const Eigen::Matrix<double, 6, 1> pred = C * eps;
  // dynamics inside the increment (dashpots, inertia) make the measured change differ; the
  // normal component must agree within 30 %, which is what a Newton iteration needs.
  EXPECT_NEAR(ds(1, 1), pred[1], 0.3 * std::abs(pred[1]));
  EXPECT_GT(C.diagonal().minCoeff(), 0.0);
}

TEST(DemMaterialPoint, LostNetworkGivesFlaggedFallback)
{
  DemMaterialPoint mp(settings(), dem::testing::loaded_packing());
  fem::Tensor<2, 3> H;
  H[0][0] = H[1][1] = 0.05; // 5 % extension in the plane: the dry cell falls apart
  const auto r = mp.update(H);
  EXPECT_TRUE(mp.last_response().fallback);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      EXPECT_TRUE(std::isfinite(r.stress[i][j]));
  EXPECT_GT(r.tangent[0][0][0][0], 0.0);
  const auto f = mp.field_values();
  EXPECT_EQ(f.back(), 1.0); // fallback flag exposed as a field
}
