// Geometry, path loss and line-of-sight terms (DESIGN §1.1-1.2).
//
// Expected values are either hand-computed numbers or direct loops over the
// element positions written from the DESIGN formulas, never the library's own
// helpers. Tolerances: 1e-12 absolute on unit-modulus phasors and positions,
// 1e-12 relative on path losses.
#include <cmath>
#include <complex>
#include <numeric>

#include <Eigen/SVD>
#include <gtest/gtest.h>

#include "airs/env/config.hpp"
#include "airs/env/geometry.hpp"
#include "airs/env/scenario.hpp"

namespace airs::env {
namespace {

constexpr double kPi = 3.14159265358979323846;

Complex phasor(double phase) { return {std::cos(phase), std::sin(phase)}; }

// A small scenario with explicit UE positions so the LoS checks are readable.
ScenarioConfig small_config() {
  ScenarioConfig c;
  c.seed = 7;
  c.num_ues = 3;
  c.ap_antennas = 6;
  c.airs_elements = 16;
  c.dirs_elements = 24;  // 6 x 4 planar array
  c.dirs_position = Vec3(0.3, 2.0, 0.1);
  c.ue_positions = {Vec3(-12.0, 170.0, 0.0), Vec3(5.0, 185.0, 1.5), Vec3(18.0, 199.0, 0.0)};
  c.airs_initial_position = Vec3(50.0, 140.0, 150.0);
  return c;
}

TEST(PathLoss, IrsLawAt100mIs75_6dB) {
  const PathLossLaw irs{35.6, 20.0};
  // 35.6 + 20 * log10(100) = 35.6 + 40.
  EXPECT_NEAR(path_loss_db(irs, 100.0), 75.6, 1e-12);
  EXPECT_NEAR(path_loss_db(irs, 1.0), 35.6, 1e-12);
  EXPECT_NEAR(path_loss_db(irs, 10.0), 55.6, 1e-12);
}

TEST(PathLoss, UeLawAt180m) {
  const PathLossLaw ue{32.6, 30.0};
  // log10(180) = 2.2552725051033060 (by hand: log10(2) + 2 log10(3) + 1),
  // so 32.6 + 67.658175153099180.
  const double log10_180 = 0.30102999566398120 + 2.0 * 0.47712125471966244 + 1.0;
  EXPECT_NEAR(log10_180, 2.2552725051033060, 1e-15);
  EXPECT_NEAR(path_loss_db(ue, 180.0), 100.25817515309918, 1e-11);
}

TEST(PathLoss, DecibelConversions) {
  EXPECT_NEAR(db_to_gain(30.0), 1e-3, 1e-18);
  EXPECT_NEAR(db_to_gain(0.0), 1.0, 1e-15);
  EXPECT_NEAR(db_to_gain(-10.0), 10.0, 1e-13);
  EXPECT_NEAR(db_to_gain(100.0), 1e-10, 1e-25);
  EXPECT_NEAR(dbm_to_w(-80.0), 1e-11, 1e-26);
  EXPECT_NEAR(dbm_to_w(30.0), 1.0, 1e-15);
  // 2 dBW = 10^0.2 W.
  EXPECT_NEAR(dbw_to_w(2.0), 1.5848931924611136, 1e-15);
}

TEST(Geometry, DirectionCosine) {
  EXPECT_NEAR(direction_cosine_x(Vec3(0, 0, 0), Vec3(3, 4, 0)), 0.6, 1e-15);
  EXPECT_NEAR(direction_cosine_x(Vec3(3, 4, 0), Vec3(0, 0, 0)), -0.6, 1e-15);
  EXPECT_NEAR(direction_cosine_x(Vec3(1, 1, 1), Vec3(1, 1, 9)), 0.0, 1e-15);
  EXPECT_NEAR(direction_cosine_x(Vec3(1, 2, 3), Vec3(3, 5, 9)), 2.0 / 7.0, 1e-15);
}

TEST(Geometry, SteeringVectorMatchesDirectFormula) {
  const double lambda = 0.05, d = 0.025;
  for (double u : {-0.93, -0.2, 0.0, 0.37, 0.81}) {
    const VectorXc a = steering_vector(16, u, lambda, d);
    ASSERT_EQ(a.size(), 16);
    for (int n = 0; n < 16; ++n) {
      const Complex expected = std::exp(Complex(0.0, -2.0 * kPi / lambda * n * d * u));
      EXPECT_NEAR(std::abs(a[n] - expected), 0.0, 1e-12) << "u=" << u << " n=" << n;
    }
  }
}

TEST(Geometry, SteeringVectorSpecialDirections) {
  // u = 0 (broadside): all ones. u = 1 with d = lambda/2: exp(-j pi n) = (-1)^n.
  const VectorXc broadside = steering_vector(9, 0.0, 0.05, 0.025);
  const VectorXc endfire = steering_vector(9, 1.0, 0.05, 0.025);
  for (int n = 0; n < 9; ++n) {
    EXPECT_NEAR(std::abs(broadside[n] - Complex(1.0, 0.0)), 0.0, 1e-15);
    EXPECT_NEAR(std::abs(endfire[n] - Complex(n % 2 == 0 ? 1.0 : -1.0, 0.0)), 0.0, 1e-12);
  }
}

TEST(Geometry, UlaPositionsAreCentredAlongX) {
  const Vec3 c(1.0, -2.0, 3.0);
  const int n = 5;
  const double d = 0.025;
  const Eigen::MatrixX3d p = ula_positions(c, n, d);
  ASSERT_EQ(p.rows(), n);
  for (int j = 0; j < n; ++j) {
    EXPECT_NEAR(p(j, 0), 1.0 + (j - 2.0) * d, 1e-15);
    EXPECT_NEAR(p(j, 1), -2.0, 1e-15);
    EXPECT_NEAR(p(j, 2), 3.0, 1e-15);
  }
  // Even count: offsets are half-integers.
  const Eigen::MatrixX3d q = ula_positions(Vec3::Zero(), 4, 1.0);
  EXPECT_NEAR(q(0, 0), -1.5, 1e-15);
  EXPECT_NEAR(q(3, 0), 1.5, 1e-15);
}

TEST(Geometry, UpaPositionsFollowRowMajorIndex) {
  const Vec3 c(0.3, 2.0, 0.1);
  const int nx = 6, nz = 4;
  const double d = 0.025;
  const Eigen::MatrixX3d p = upa_xz_positions(c, nx, nz, d);
  ASSERT_EQ(p.rows(), nx * nz);
  for (int r = 0; r < nz; ++r) {
    for (int col = 0; col < nx; ++col) {
      const int i = r * nx + col;
      EXPECT_NEAR(p(i, 0), 0.3 + (col - 2.5) * d, 1e-15);
      EXPECT_NEAR(p(i, 1), 2.0, 1e-15);
      EXPECT_NEAR(p(i, 2), 0.1 + (r - 1.5) * d, 1e-15);
    }
  }
}

TEST(Geometry, UpaShapeKnownSizes) {
  int nx = 0, nz = 0;
  upa_shape(1024, nx, nz);
  EXPECT_EQ(nx, 32);
  EXPECT_EQ(nz, 32);
  upa_shape(512, nx, nz);  // sqrt(512) = 22.6; largest divisor <= 22.6 is 16
  EXPECT_EQ(nx * nz, 512);
  EXPECT_EQ(nz, 16);
  EXPECT_EQ(nx, 32);
  upa_shape(2048, nx, nz);  // sqrt = 45.25 -> 32
  EXPECT_EQ(nz, 32);
  EXPECT_EQ(nx, 64);
  upa_shape(13, nx, nz);  // prime: one row
  EXPECT_EQ(nz, 1);
  EXPECT_EQ(nx, 13);
  upa_shape(1, nx, nz);
  EXPECT_EQ(nz, 1);
  EXPECT_EQ(nx, 1);
}

TEST(Geometry, UpaShapeIsLargestDivisorNotAboveSqrt) {
  for (int n = 1; n <= 3000; ++n) {
    int expected_nz = 1;
    for (int q = 1; q * q <= n; ++q) {
      if (n % q == 0) expected_nz = q;
    }
    int nx = 0, nz = 0;
    upa_shape(n, nx, nz);
    ASSERT_EQ(nz, expected_nz) << "n=" << n;
    ASSERT_EQ(nx * nz, n) << "n=" << n;
  }
}

// Direct loop over element-to-antenna distances, positions from DESIGN §1.2.
MatrixXc direct_near_field(const Vec3& ap, int m, const Vec3& dirs, int nx, int nz, double d,
                           double lambda) {
  MatrixXc h(nx * nz, m);
  for (int j = 0; j < m; ++j) {
    const Vec3 aj = ap + Vec3((j - (m - 1) / 2.0) * d, 0.0, 0.0);
    const double dj = (aj - dirs).norm();
    for (int r = 0; r < nz; ++r) {
      for (int c = 0; c < nx; ++c) {
        const Vec3 e = dirs + Vec3((c - (nx - 1) / 2.0) * d, 0.0, (r - (nz - 1) / 2.0) * d);
        const double dji = (aj - e).norm();
        h(r * nx + c, j) = phasor(-2.0 * kPi / lambda * (dji - dj));
      }
    }
  }
  return h;
}

TEST(Geometry, NearFieldLosMatchesDirectLoop) {
  const Vec3 ap(0.0, 0.0, 0.0), dirs(0.3, 2.0, 0.1);
  const int m = 6, nx = 6, nz = 4;
  const double d = 0.025, lambda = 0.05;
  Eigen::MatrixX3d elements(nx * nz, 3), antennas(m, 3);
  for (int r = 0; r < nz; ++r)
    for (int c = 0; c < nx; ++c)
      elements.row(r * nx + c) =
          (dirs + Vec3((c - (nx - 1) / 2.0) * d, 0.0, (r - (nz - 1) / 2.0) * d)).transpose();
  for (int j = 0; j < m; ++j) antennas.row(j) = (ap + Vec3((j - (m - 1) / 2.0) * d, 0.0, 0.0)).transpose();
  const MatrixXc h = near_field_los(elements, dirs, antennas, lambda);
  const MatrixXc expected = direct_near_field(ap, m, dirs, nx, nz, d, lambda);
  ASSERT_EQ(h.rows(), nx * nz);
  ASSERT_EQ(h.cols(), m);
  EXPECT_LT((h - expected).cwiseAbs().maxCoeff(), 1e-12);
  // Near field: the phases are not those of a far-field (rank-one) product.
  Eigen::JacobiSVD<MatrixXc> svd(h);
  EXPECT_GT(svd.singularValues()[1], 1e-3 * svd.singularValues()[0]);
}

TEST(Geometry, ScenarioLosDsMatchesDesignPositions) {
  const ScenarioConfig cfg = small_config();
  const Scenario sc(cfg);
  const MatrixXc expected =
      direct_near_field(cfg.ap_position, cfg.ap_antennas, cfg.dirs_position, 6, 4, cfg.spacing_m, cfg.wavelength_m);
  ASSERT_EQ(sc.los_ds().rows(), 24);
  ASSERT_EQ(sc.los_ds().cols(), 6);
  EXPECT_LT((sc.los_ds() - expected).cwiseAbs().maxCoeff(), 1e-12);
  // Positions exposed by the scenario follow the same formulas.
  for (int j = 0; j < cfg.ap_antennas; ++j)
    EXPECT_NEAR(sc.ap_antenna_positions()(j, 0), (j - 2.5) * cfg.spacing_m, 1e-15);
  EXPECT_NEAR(sc.dirs_element_positions()(7, 0), 0.3 + (1 - 2.5) * cfg.spacing_m, 1e-15);
  EXPECT_NEAR(sc.dirs_element_positions()(7, 2), 0.1 + (1 - 1.5) * cfg.spacing_m, 1e-15);
}

TEST(Geometry, PaperLosDsIsUnitModulus) {
  ScenarioConfig cfg;  // paper defaults: N_D = 1024, M = 12
  const Scenario sc(cfg);
  ASSERT_EQ(sc.los_ds().rows(), 1024);
  ASSERT_EQ(sc.los_ds().cols(), 12);
  EXPECT_LT((sc.los_ds().cwiseAbs().array() - 1.0).abs().maxCoeff(), 1e-12);
}

TEST(Geometry, AirsLosIsUnitModulusAndMatchesSteeringFormula) {
  const ScenarioConfig cfg = small_config();
  const Scenario sc(cfg);
  const Vec3 pos(-100.0, 90.0, 250.0);
  const AirsGeometry g = sc.airs_geometry(pos);
  const int na = cfg.airs_elements, m = cfg.ap_antennas, k_ues = cfg.num_ues;
  const double kd = 2.0 * kPi / cfg.wavelength_m * cfg.spacing_m;
  ASSERT_EQ(g.los_ua.rows(), na);
  ASSERT_EQ(g.los_ua.cols(), k_ues);
  ASSERT_EQ(g.los_as.rows(), na);
  ASSERT_EQ(g.los_as.cols(), m);
  EXPECT_LT((g.los_ua.cwiseAbs().array() - 1.0).abs().maxCoeff(), 1e-12);
  EXPECT_LT((g.los_as.cwiseAbs().array() - 1.0).abs().maxCoeff(), 1e-12);
  for (int k = 0; k < k_ues; ++k) {
    const Vec3 to_ue = cfg.ue_positions[k] - pos;
    const double u = to_ue.x() / to_ue.norm();
    for (int n = 0; n < na; ++n) EXPECT_NEAR(std::abs(g.los_ua(n, k) - phasor(-kd * n * u)), 0.0, 1e-12);
  }
  const Vec3 to_ap = cfg.ap_position - pos;
  const double u_a = to_ap.x() / to_ap.norm();  // AIRS -> AP
  const double u_s = -u_a;                      // AP -> AIRS
  for (int n = 0; n < na; ++n)
    for (int j = 0; j < m; ++j)
      EXPECT_NEAR(std::abs(g.los_as(n, j) - phasor(-kd * (n * u_a + j * u_s))), 0.0, 1e-12);
}

TEST(Geometry, AirsApLosIsRankOne) {
  const ScenarioConfig cfg = small_config();
  const Scenario sc(cfg);
  for (const Vec3& pos : {Vec3(-100.0, 90.0, 250.0), Vec3(250.0, 340.0, 400.0), Vec3(0.0, -160.0, 100.0)}) {
    const AirsGeometry g = sc.airs_geometry(pos);
    Eigen::JacobiSVD<MatrixXc> svd(g.los_as);
    const Eigen::VectorXd s = svd.singularValues();
    // ||a_N a_M^T|| = sqrt(N M) for unit-modulus vectors.
    EXPECT_NEAR(s[0], std::sqrt(double(cfg.airs_elements * cfg.ap_antennas)), 1e-9);
    EXPECT_LT(s[1], 1e-9 * s[0]);
  }
}

TEST(Geometry, ScenarioPathLossesMatchDistances) {
  ScenarioConfig cfg = small_config();
  cfg.aj_position = Vec3(200.0, 200.0, 0.0);
  const Scenario sc(cfg);
  for (int k = 0; k < cfg.num_ues; ++k) {
    const double d_us = cfg.ue_positions[k].norm();
    const double d_ud = (cfg.ue_positions[k] - cfg.dirs_position).norm();
    EXPECT_NEAR(sc.path_loss_us_db()[k], 32.6 + 30.0 * std::log10(d_us), 1e-12);
    EXPECT_NEAR(sc.path_loss_ud_db()[k], 32.6 + 30.0 * std::log10(d_ud), 1e-12);
  }
  EXPECT_NEAR(sc.path_loss_ds_db(), 35.6 + 20.0 * std::log10(cfg.dirs_position.norm()), 1e-12);
  EXPECT_NEAR(sc.path_loss_aj_db(), 32.6 + 30.0 * std::log10(200.0 * std::sqrt(2.0)), 1e-12);
  const Vec3 pos(-100.0, 90.0, 250.0);
  const AirsGeometry g = sc.airs_geometry(pos);
  EXPECT_NEAR(g.path_loss_as_db, 35.6 + 20.0 * std::log10(pos.norm()), 1e-12);
  for (int k = 0; k < cfg.num_ues; ++k)
    EXPECT_NEAR(g.path_loss_ua_db[k], 32.6 + 30.0 * std::log10((cfg.ue_positions[k] - pos).norm()), 1e-12);
}

TEST(Geometry, UePlacementInsideSquareAndSeeded) {
  ScenarioConfig cfg;
  cfg.num_ues = 50;
  cfg.ap_antennas = 50;
  cfg.dirs_elements = 4;
  cfg.seed = 11;
  const Scenario a(cfg), b(cfg);
  cfg.seed = 12;
  const Scenario c(cfg);
  bool any_differs = false;
  for (int k = 0; k < 50; ++k) {
    const Vec3 p = a.ue_positions()[k];
    EXPECT_LE(std::abs(p.x() - 0.0), 20.0);
    EXPECT_LE(std::abs(p.y() - 180.0), 20.0);
    EXPECT_EQ(p.z(), 0.0);
    EXPECT_EQ(p, b.ue_positions()[k]);
    any_differs = any_differs || (p - c.ue_positions()[k]).norm() > 1e-6;
  }
  EXPECT_TRUE(any_differs);
}

TEST(AirsGrid, PaperGridHas847PositionsAndRoundTrips) {
  const AirsGrid grid;  // defaults are the paper's grid
  EXPECT_EQ(grid.nx(), 11);
  EXPECT_EQ(grid.ny(), 11);
  EXPECT_EQ(grid.nz(), 7);
  EXPECT_EQ(grid.size(), 847);
  for (int idx = 0; idx < grid.size(); ++idx) {
    const int ix = idx % 11, iy = (idx / 11) % 11, iz = idx / 121;
    const Vec3 p = grid.position(idx);
    EXPECT_NEAR(p.x(), -250.0 + 50.0 * ix, 1e-12);
    EXPECT_NEAR(p.y(), -160.0 + 50.0 * iy, 1e-12);
    EXPECT_NEAR(p.z(), 100.0 + 50.0 * iz, 1e-12);
    EXPECT_TRUE(grid.contains(p));
    EXPECT_EQ(grid.nearest_index(p), idx);
    // A point within half a step (kept inside the box) maps to the same index.
    const Vec3 off(ix < 10 ? 12.0 : -12.0, iy > 0 ? -20.0 : 20.0, iz < 6 ? 24.0 : -24.0);
    EXPECT_EQ(grid.nearest_index(p + off), idx);
  }
  EXPECT_FALSE(grid.contains(Vec3(0.0, 0.0, 99.0)));
  EXPECT_FALSE(grid.contains(Vec3(0.0, 341.0, 200.0)));
  EXPECT_FALSE(grid.contains(Vec3(-251.0, 0.0, 200.0)));
}

}  // namespace
}  // namespace airs::env
