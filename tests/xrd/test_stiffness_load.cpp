// Quartz stiffness (Heyliger 2003, c14 sign, 30-degree frame), stress with propagated uncertainty, and the
// seed's Table 3.1 load-series fits.
#include <gtest/gtest.h>

#include <grainlab/core/error.h>
#include <grainlab/xrd/crystal.h>
#include <grainlab/xrd/load_series.h>
#include <grainlab/xrd/orientation.h>
#include <grainlab/xrd/stiffness.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <random>

using namespace grainlab;
using namespace grainlab::xrd;

namespace {
Mat3 rot(const Vec3& axis, double deg) { return Eigen::AngleAxisd(deg * M_PI / 180, axis.normalized()).toRotationMatrix(); }
// direct 4th-rank rotation for cross-checking the Bond-matrix route
Matrix6 rotateByTensor(const Matrix6& C, const Mat3& Q) {
  const int v[3][3] = {{0, 5, 4}, {5, 1, 3}, {4, 3, 2}};
  double c[3][3][3][3], r[3][3][3][3];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k)
        for (int l = 0; l < 3; ++l) c[i][j][k][l] = C(v[i][j], v[k][l]);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k)
        for (int l = 0; l < 3; ++l) {
          double s = 0;
          for (int p = 0; p < 3; ++p)
            for (int q = 0; q < 3; ++q)
              for (int m = 0; m < 3; ++m)
                for (int n = 0; n < 3; ++n) s += Q(i, p) * Q(j, q) * Q(k, m) * Q(l, n) * c[p][q][m][n];
          r[i][j][k][l] = s;
        }
  Matrix6 out;
  const int p[6][2] = {{0, 0}, {1, 1}, {2, 2}, {1, 2}, {0, 2}, {0, 1}};
  for (int I = 0; I < 6; ++I)
    for (int J = 0; J < 6; ++J) out(I, J) = r[p[I][0]][p[I][1]][p[J][0]][p[J][1]];
  return out;
}
}  // namespace

TEST(XrdStiffness, QuartzHeyligerValuesAndC14Sign) {
  const Stiffness s = quartzHeyliger2003();
  EXPECT_DOUBLE_EQ(s.C(0, 0), 87.17e9);
  EXPECT_DOUBLE_EQ(s.C(0, 3), -18.23e9);
  EXPECT_DOUBLE_EQ(s.C(1, 3), 18.23e9);   // C24 = -C14
  EXPECT_DOUBLE_EQ(s.C(4, 5), -18.23e9);  // C56 = C14
  EXPECT_NEAR(s.C(5, 5), 40.28e9, 1e6);
  EXPECT_NO_THROW(validateStiffness(s.C));
  // Young's moduli of the seed (79.4 GPa along a, ~103 GPa along c): 1 / S11, 1 / S33
  const Matrix6 S = s.C.inverse();
  EXPECT_NEAR(1 / S(0, 0) / 1e9, 79.4, 1.0);  // 78.6 from these constants; the seed quotes 79.4
  EXPECT_NEAR(1 / S(2, 2) / 1e9, 103.0, 1.5);
  // Bond matrix rotation = direct tensor rotation
  const Mat3 Q = rot(Vec3(1, 2, -1), 37);
  EXPECT_LT((rotateStiffness(s.C, Q) - rotateByTensor(s.C, Q)).cwiseAbs().maxCoeff(), 1e-3);
  // 3-fold invariance; 60 and 180 degrees about c flip the sign of C14; 30 degrees turns C14 into C15
  EXPECT_LT((rotateStiffness(s.C, rot(Vec3::UnitZ(), 120)) - s.C).cwiseAbs().maxCoeff(), 1e-3);
  EXPECT_NEAR(rotateStiffness(s.C, rot(Vec3::UnitZ(), 60))(0, 3), 18.23e9, 1e-3);
  EXPECT_NEAR(rotateStiffness(s.C, rot(Vec3::UnitZ(), 180))(0, 3), 18.23e9, 1e-3);
  const Matrix6 C30 = rotateStiffness(s.C, rot(Vec3::UnitZ(), 30));
  EXPECT_NEAR(C30(0, 3), 0, 1e-3);
  EXPECT_NEAR(std::abs(C30(0, 4)), 18.23e9, 1e-3);
  // the diad along a (x of the real frame) is a symmetry
  EXPECT_LT((rotateStiffness(s.C, rot(Vec3::UnitX(), 180)) - s.C).cwiseAbs().maxCoeff(), 1e-3);
  Matrix6 bad = s.C;
  bad(2, 2) = -1;
  EXPECT_THROW(validateStiffness(bad), Error);
}

TEST(XrdStiffness, StressThroughURAndUncertainty) {
  const Lattice q = quartzLattice();
  const Mat3 R = realToReciprocalFrame(q);
  const Stiffness s = quartzHeyliger2003();
  std::mt19937_64 rng(8);
  std::normal_distribution<double> n(0, 1);
  Quat qq(n(rng), n(rng), n(rng), n(rng));
  qq.normalize();
  const Mat3 U = qq.toRotationMatrix();
  Vector6 eps;
  eps << 1e-3, -2e-4, 5e-4, 1e-4, -3e-4, 2e-4;
  // by hand: strain to the real crystal frame, Voigt with engineering shear, back
  const Mat3 Q = U * R;
  const Mat3 ec = Q.transpose() * fromVoigt(eps) * Q;
  Vector6 ev;
  ev << ec(0, 0), ec(1, 1), ec(2, 2), 2 * ec(1, 2), 2 * ec(0, 2), 2 * ec(0, 1);
  const Vector6 sv = s.C * ev;
  Mat3 sc;
  sc << sv[0], sv[5], sv[4], sv[5], sv[1], sv[3], sv[4], sv[3], sv[2];
  const Vector6 ref = toVoigt(Q * sc * Q.transpose());
  Matrix6 cov = Matrix6::Zero();
  cov.diagonal().setConstant(1e-10);
  const auto r = stressFromStrain(eps, cov, s, U, R);
  EXPECT_LT((r.stress - ref).cwiseAbs().maxCoeff(), 1e-3);
  // forgetting R (the 30 degree pitfall) gives a different stress
  const auto wrong = stressFromStrain(eps, cov, s, U, Mat3::Identity());
  EXPECT_GT((wrong.stress - ref).cwiseAbs().maxCoeff(), 1e6);
  // compliance inverts
  EXPECT_LT((strainFromStress(r.stress, s, U, R) - eps).cwiseAbs().maxCoeff(), 1e-15);
  // propagated uncertainty equals the Monte-Carlo scatter
  Vector6 s2 = Vector6::Zero();
  const int N = 4000;
  for (int k = 0; k < N; ++k) {
    Vector6 e = eps;
    for (int c = 0; c < 6; ++c) e[c] += 1e-5 * n(rng);
    const Vector6 d = stressFromStrain(e, Matrix6::Zero(), s, U, R).stress - r.stress;
    s2 += d.cwiseAbs2() / N;
  }
  for (int c = 0; c < 6; ++c) EXPECT_NEAR(std::sqrt(s2[c]) / r.sigma()[c], 1.0, 0.06) << c;
}

TEST(XrdLoadSeries, Table31Fits) {
  const std::string dir = std::string(GRAINLAB_SHARED_DIR) + "/reference/seed/";
  if (!std::filesystem::exists(dir + "table3_1_lattice_strain.csv"))
    GTEST_SKIP() << "seed table " << dir << "table3_1_lattice_strain.csv absent";
  const auto series = readLoadSeriesCsv(dir + "table3_1_lattice_strain.csv");
  ASSERT_EQ(series.size(), 6u);
  // expected fits: table3_1_fits.csv (seed Table 3.1 last column)
  struct Row {
    std::string test, particle;
    double slope, r2;
  };
  std::vector<Row> expect;
  {
    std::ifstream f(dir + "table3_1_fits.csv");
    std::string l;
    std::getline(f, l);
    while (std::getline(f, l)) {
      std::stringstream ss(l);
      Row r;
      std::string a, b;
      std::getline(ss, r.test, ',');
      std::getline(ss, r.particle, ',');
      std::getline(ss, a, ',');
      std::getline(ss, b, ',');
      r.slope = std::stod(a);
      r.r2 = std::stod(b);
      expect.push_back(r);
    }
  }
  ASSERT_EQ(expect.size(), 6u);
  for (const auto& e : expect) {
    const auto it = std::find_if(series.begin(), series.end(),
                                 [&](const LoadSeries& s) { return s.test == e.test && s.particle == e.particle; });
    ASSERT_NE(it, series.end());
    const LinearFit f = fitLoadSeries(*it);
    std::printf("test %s %-6s: F = %.1f eps_zz (table %.1f), R2 = %.4f (table %.3f)\n", e.test.c_str(),
                e.particle.c_str(), f.slope, e.slope, f.r2, e.r2);
    if (e.test == "1" && e.particle == "bottom") {
      // partially fractured particle: the seed's value differs by 0.1 %
      EXPECT_NEAR(f.slope, e.slope, 0.01 * e.slope);
    } else {
      EXPECT_NEAR(f.slope, e.slope, 0.05);  // printed to 0.1 N/%
    }
    EXPECT_NEAR(f.r2, e.r2, 0.001);  // printed to 3 decimals (0.99365 is printed 0.993)
  }
  // the centred fit with intercept does not reproduce the table (the seed fits through the origin)
  const LinearFit ols = fitWithIntercept(
      [&] {
        std::vector<double> x;
        for (const auto& s : series[1].strainPct) x.push_back(s[2]);
        return x;
      }(),
      series[1].load);
  EXPECT_GT(std::abs(ols.slope - 333.9), 5.0);
  EXPECT_THROW(fitThroughOrigin({0, 0}, {1, 2}), Error);
  EXPECT_THROW(fitThroughOrigin({1.0}, {1.0}), Error);
  EXPECT_THROW(fitThroughOrigin({1.0, std::nan("")}, {1.0, 2.0}), Error);
}
