// The rank-one secant correction of a tangent (dem::secant_update), against its defining
// properties: it reproduces the measured increment, leaves the unprobed directions alone, and
// bounds the stiffness along the increment.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "dem/homogenization.h"

using namespace meniscus::dem;
using Vec6 = Eigen::Matrix<double, 6, 1>;

namespace
{
const Vec6 W = (Vec6() << 1, 1, 1, 2, 2, 2).finished(); // a : b = a . W b, tensor shears

Mat6 spd_stiffness()
{
  // An anisotropic, positive definite and not major-symmetric operator of a plausible size.
  Mat6 C = isotropic_stiffness(5e7, 0.25);
  C(0, 1) += 3e6;
  C(5, 1) += 1e6;
  return C;
}

Vec6 increment()
{
  return (Vec6() << 2e-4, -1e-3, 0, 0, 0, 3e-4).finished();
}

/// Directional stiffness (e : C' e) / (e : e).
double along(const Mat6 &C, const Vec6 &e)
{
  return e.cwiseProduct(W).dot(C * e) / e.cwiseProduct(W).dot(e);
}
} // namespace

TEST(SecantUpdate, ReproducesTheMeasuredIncrementAndKeepsTheOtherDirections)
{
  const Mat6 C = spd_stiffness();
  const Vec6 e = increment();
  // a softer, rotated response: half the tangent's along e plus a dilatant lateral change
  const Vec6 ds = 0.5 * (C * e) + (Vec6() << 4e3, 0, 1e3, 0, 0, 0).finished();
  const Mat6 S  = secant_update(C, e, ds);
  EXPECT_LT((S * e - ds).norm(), 1e-12 * ds.norm());
  // Any x with x : e = 0 is mapped as before.
  Vec6 x = (Vec6() << 1, 2, -1, 0.5, 0, 0.7).finished();
  x -= (x.cwiseProduct(W).dot(e) / e.cwiseProduct(W).dot(e)) * e;
  ASSERT_LT(std::abs(x.cwiseProduct(W).dot(e)), 1e-15);
  EXPECT_LT((S * x - C * x).norm(), 1e-12 * (C * x).norm());
}

TEST(SecantUpdate, BoundsTheStiffnessAlongTheIncrement)
{
  const Mat6 C = spd_stiffness();
  const Vec6 e = increment();
  const Vec6 lateral = (Vec6() << 4e3, 0, 1e3, 0, 0, 0).finished();
  for (const double factor : {-0.3, 0.0, 0.01, 3.0})
    {
      const Vec6 ds = factor * (C * e) + lateral;
      const Mat6 S  = secant_update(C, e, ds, 0.02);
      const double expected = std::clamp(along(C, e) * factor + lateral.cwiseProduct(W).dot(e) / e.cwiseProduct(W).dot(e),
                                         0.02 * along(C, e), along(C, e));
      EXPECT_NEAR(along(S, e), expected, 1e-10 * along(C, e)) << "factor " << factor;
      // Only the component along e was moved: what S e misses of ds is parallel to e.
      const Vec6 miss = S * e - ds;
      EXPECT_LT((miss - (miss.dot(e) / e.dot(e)) * e).norm(), 1e-9 * ds.norm() + 1e-6) << "factor " << factor;
    }
}

TEST(SecantUpdate, NoiseLevelIncrementsLeaveTheTangentAlone)
{
  const Mat6 C = spd_stiffness();
  const Vec6 e = 1e-3 * increment(); // |e| ~ 1e-6
  const Vec6 ds = 0.5 * (C * e);
  EXPECT_EQ((secant_update(C, e, ds, 0.02, 1e-5) - C).norm(), 0.0);
  EXPECT_GT((secant_update(C, e, ds, 0.02, 1e-7) - C).norm(), 0.0);
}

// The guard every tangent kind passes before the FE side sees it.
TEST(TangentGuard, KeepsSofteningAndReplacesSingularOrNanOperators)
{
  // A softening operator (indefinite symmetric part) is a material answer, not an error.
  HomogenizedResponse soft;
  soft.tangent       = spd_stiffness();
  soft.tangent(1, 1) = -0.3 * soft.tangent(1, 1);
  const Mat6 kept    = soft.tangent;
  EXPECT_FALSE(guard_tangent(soft, 1e4));
  EXPECT_FALSE(soft.fallback);
  EXPECT_EQ((soft.tangent - kept).norm(), 0.0);

  // Singular: what probes that change nothing give (a zero matrix), and a rank-deficient one.
  const double E = 1e4, nu = 0.2;
  HomogenizedResponse zero;
  EXPECT_TRUE(guard_tangent(zero, E));
  EXPECT_TRUE(zero.fallback);
  EXPECT_EQ((zero.tangent - isotropic_stiffness(E, nu)).norm(), 0.0);
  HomogenizedResponse deficient;
  deficient.tangent = spd_stiffness();
  deficient.tangent.row(4) = deficient.tangent.row(3); // two equal rows: rank 5
  EXPECT_TRUE(guard_tangent(deficient, E));
  // The fallback keeps the rejected operator's order of magnitude (1e-3 of its largest
  // singular value, here above the floor E).
  const double largest = singular_values(spd_stiffness())[5];
  EXPECT_GT(deficient.tangent(0, 0), isotropic_stiffness(E, nu)(0, 0));
  EXPECT_LT(deficient.tangent(0, 0), isotropic_stiffness(2e-3 * largest, nu)(0, 0));

  HomogenizedResponse nan;
  nan.tangent       = spd_stiffness();
  nan.tangent(2, 3) = std::nan("");
  EXPECT_TRUE(guard_tangent(nan, E));
  EXPECT_TRUE(nan.tangent.allFinite());
  EXPECT_EQ((nan.tangent - isotropic_stiffness(E, nu)).norm(), 0.0);
}
