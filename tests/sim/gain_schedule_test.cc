#include "sim/aircraft/gain_schedule.h"

#include <cmath>
#include <fstream>
#include <sstream>
#include <string>

#include "gtest/gtest.h"

namespace viab::aircraft {
namespace {

class GainScheduleTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    absl::StatusOr<GainSchedule> s = GainSchedule::Build(Aircraft());
    ASSERT_TRUE(s.ok()) << s.status();
    schedule_ = new GainSchedule(*std::move(s));
  }
  static void TearDownTestSuite() { delete schedule_; }
  static const GainSchedule* schedule_;
};
const GainSchedule* GainScheduleTest::schedule_ = nullptr;

TEST_F(GainScheduleTest, TimeScaleSeparationAndRanges) {
  const GainSchedule& s = *schedule_;
  for (size_t i = 0; i < s.altitudes().size(); ++i) {
    for (size_t k = 0; k < s.speeds().size(); ++k) {
      const ReferenceGains& g = s.node(static_cast<int>(i), static_cast<int>(k)).gains;
      EXPECT_NEAR(g.k_p / g.k_mu, 10, 1e-12);
      EXPECT_NEAR(g.k_q / g.k_alpha, 10, 1e-12);
      EXPECT_NEAR(g.k_r / g.k_beta, 10, 1e-12);
      for (double k_rate : {g.k_p, g.k_q, g.k_r}) {
        EXPECT_GT(k_rate, 1.0);
        EXPECT_LE(k_rate, 40.0 / 3 + 1e-12);  // actuator bound
      }
    }
  }
  // Gains grow with speed (more dynamic pressure, smaller wind-induced angle).
  for (size_t k = 1; k < s.speeds().size(); ++k) {
    EXPECT_GT(s.node(2, static_cast<int>(k)).gains.k_mu,
              s.node(2, static_cast<int>(k - 1)).gains.k_mu);
  }
}

TEST_F(GainScheduleTest, MultilinearInterpolation) {
  const GainSchedule& s = *schedule_;
  const ReferenceGains at_node = s.At(s.altitudes()[1], s.speeds()[2]);
  EXPECT_DOUBLE_EQ(at_node.k_alpha, s.node(1, 2).gains.k_alpha);
  // Centre of a cell: mean of the four corners.
  const double h = 0.5 * (s.altitudes()[1] + s.altitudes()[2]);
  const double v = 0.5 * (s.speeds()[2] + s.speeds()[3]);
  const double mean = 0.25 * (s.node(1, 2).gains.k_mu + s.node(1, 3).gains.k_mu +
                              s.node(2, 2).gains.k_mu + s.node(2, 3).gains.k_mu);
  EXPECT_NEAR(s.At(h, v).k_mu, mean, 1e-12);
  // Held outside the grid.
  EXPECT_DOUBLE_EQ(s.At(5000, 100).k_q, s.node(0, 0).gains.k_q);
  EXPECT_DOUBLE_EQ(s.At(20000, 400).k_r, s.node(4, 4).gains.k_r);
  // Continuous along a line through the grid.
  double prev = s.At(9980, 150).k_alpha;
  for (double vv = 150; vv <= 250; vv += 0.1) {
    const double g = s.At(9980, vv).k_alpha;
    ASSERT_LT(std::abs(g - prev), 1e-3);
    prev = g;
  }
}

TEST_F(GainScheduleTest, CsvOutput) {
  const std::string csv = schedule_->ToCsv();
  std::istringstream in(csv);
  std::string line;
  int lines = 0;
  std::getline(in, line);
  EXPECT_EQ(line.rfind("h_m,v_k_mps,k_alpha,k_beta,k_mu,k_p,k_q,k_r", 0), 0u);
  while (std::getline(in, line)) ++lines;
  EXPECT_EQ(lines, 25);
  const std::string path = ::testing::TempDir() + "/gains.csv";
  ASSERT_TRUE(schedule_->WriteCsv(path).ok());
  std::ifstream f(path);
  std::stringstream back;
  back << f.rdbuf();
  EXPECT_EQ(back.str(), csv);
  EXPECT_FALSE(schedule_->WriteCsv("/nonexistent-dir/x.csv").ok());
}

// The directional pair has its own design wind: K_r and K_beta scale with
// sqrt(atan(3 / V) / atan(W / V)), and the other pairs (the reduced model's K_alpha, K_mu) do not
// move.
TEST(GainSchedule, DirectionalPairHasItsOwnDesignWind) {
  GainDesign same;
  same.directional_design_wind = same.design_wind;
  absl::StatusOr<GainSchedule> a = GainSchedule::Build(Aircraft(), same);
  absl::StatusOr<GainSchedule> b = GainSchedule::Build(Aircraft());  // 12 m/s
  ASSERT_TRUE(a.ok() && b.ok());
  for (double v : {160.0, 200.0, 240.0}) {
    const ReferenceGains ga = a->At(10000, v), gb = b->At(10000, v);
    const double ratio = std::sqrt(std::atan(3.0 / v) / std::atan(12.0 / v));
    EXPECT_NEAR(gb.k_r / ga.k_r, ratio, 1e-9) << v;
    EXPECT_NEAR(gb.k_beta / ga.k_beta, ratio, 1e-9) << v;
    EXPECT_NEAR(ratio, 0.5, 0.002);
    EXPECT_EQ(gb.k_alpha, ga.k_alpha);
    EXPECT_EQ(gb.k_mu, ga.k_mu);
    EXPECT_EQ(gb.k_p, ga.k_p);
    EXPECT_EQ(gb.k_q, ga.k_q);
  }
}

TEST(GainSchedule, RejectsBadDesigns) {
  GainDesign d;
  d.speeds = {200};
  EXPECT_FALSE(GainSchedule::Build(Aircraft(), d).ok());
  d = GainDesign();
  d.altitudes = {10000, 9000};
  EXPECT_FALSE(GainSchedule::Build(Aircraft(), d).ok());
  d = GainDesign();
  d.time_scale_separation = 0;
  EXPECT_FALSE(GainSchedule::Build(Aircraft(), d).ok());
  d = GainDesign();
  d.directional_design_wind = 0;
  EXPECT_FALSE(GainSchedule::Build(Aircraft(), d).ok());
  // A node without trim fails the build and names it.
  d = GainDesign();
  d.speeds = {60, 200};
  const absl::StatusOr<GainSchedule> s = GainSchedule::Build(Aircraft(), d);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.status().message().find("V_K=60"), std::string::npos) << s.status();
}

}  // namespace
}  // namespace viab::aircraft
