// The min-max split follows the declared structure and keeps the min-max value.
#include "solver/separation.h"

#include <limits>
#include <random>

#include "gtest/gtest.h"
#include "solver/finite_differences.h"
#include "solver/models/examples.h"
#include "tests/solver/test_specs.h"

namespace viab {
namespace {

// Structure of the paper's reduced aircraft: states h V gamma chi alpha mu dT, controls
// alpha_c beta_c mu_c dT_c, disturbances u_W v_W w_W.
Structure AircraftLike() {
  Structure s;
  s.control.assign(7, std::vector<bool>(4, false));
  s.disturbance.assign(7, std::vector<bool>(3, false));
  s.state.assign(7, true);
  s.state[3] = false;
  for (int i : {1, 2, 3, 6}) s.disturbance[i] = {true, true, true};
  s.control[4][0] = true;
  s.control[5][2] = true;
  s.control[6][3] = true;
  return s;
}

TEST(SeparationTest, AircraftStructureSplitsIntoFourGroups) {
  CandidateSet u({{0, 6}, {0}, {-7.5, 7.5}, {80, 100}});
  CandidateSet v({{-3, 3}, {-3, 3}, {-3, 3}});
  SeparationPlan plan = PlanSeparation(AircraftLike(), u, v);
  // h (no inputs), alpha (alpha_c), mu (mu_c), and {dT_c, wind}.
  ASSERT_EQ(plan.groups.size(), 4u);
  EXPECT_EQ(plan.dense_term_evaluations, 7 * 8 * 8);
  // h: 1, alpha: 2, mu: 2, wind group: 3 v-terms x 8 + 1 uv-term x 2 x 8.
  EXPECT_EQ(plan.split_term_evaluations, 1 + 2 + 2 + 3 * 8 + 16);
  // Columns: h 1, V/gamma/chi 8 each, alpha 2, mu 2, dT 2 x 8.
  EXPECT_EQ(plan.columns, 1 + 24 + 2 + 2 + 16);
}

// The split min-max equals the dense one for random tables and gradients.
TEST(SeparationTest, SplitMinMaxEqualsDenseMinMax) {
  const Structure s = AircraftLike();
  CandidateSet u({{0, 3, 6}, {0}, {-7.5, 7.5}, {80, 90, 100}});
  CandidateSet v({{-3, 3}, {-3, 0, 3}, {-3, 3}});
  SeparationPlan plan = PlanSeparation(s, u, v);
  std::mt19937 rng(7);
  std::normal_distribution<double> normal;
  for (int trial = 0; trial < 50; ++trial) {
    std::vector<double> column(plan.columns), dr(7), dl(7);
    for (double& c : column) c = normal(rng);
    for (int i = 0; i < 7; ++i) {
      dr[i] = normal(rng);
      dl[i] = normal(rng);
    }
    // Dense: every (u, v) of the full product, each term's column found by projection.
    std::vector<double> uu(4), vv(3);
    double dense = std::numeric_limits<double>::infinity();
    for (int64_t a = 0; a < u.size(); ++a) {
      u.Combination(a, absl::MakeSpan(uu));
      double worst = -std::numeric_limits<double>::infinity();
      for (int64_t b = 0; b < v.size(); ++b) {
        v.Combination(b, absl::MakeSpan(vv));
        double sum = 0;
        for (const TermLayout& t : plan.terms) {
          int64_t ai = 0, bi = 0;
          for (int c : t.controls) {
            const auto& vals = u.values(c);
            ai = ai * vals.size() + (std::find(vals.begin(), vals.end(), uu[c]) - vals.begin());
          }
          for (int c : t.disturbances) {
            const auto& vals = v.values(c);
            bi = bi * vals.size() + (std::find(vals.begin(), vals.end(), vv[c]) - vals.begin());
          }
          const double f = column[t.first_column + ai * t.disturbance_combos + bi];
          sum += UpwindTerm(f, dr[t.state], dl[t.state]);
        }
        worst = std::max(worst, sum);
      }
      dense = std::min(dense, worst);
    }
    // Split, as the fast scheme evaluates it.
    double split = 0;
    for (const Group& g : plan.groups) {
      double best = std::numeric_limits<double>::infinity();
      for (int64_t a = 0; a < g.control_combos; ++a) {
        double worst = -std::numeric_limits<double>::infinity();
        for (int64_t b = 0; b < g.disturbance_combos; ++b) {
          double sum = 0;
          for (const auto* list : {&g.v_terms, &g.uv_terms}) {
            for (const GroupTerm& t : *list) {
              const int i = plan.terms[t.term].state;
              sum +=
                  UpwindTerm(column[t.control_column[a] + t.disturbance_column[b]], dr[i], dl[i]);
            }
          }
          worst = std::max(worst, sum);
        }
        for (const GroupTerm& t : g.u_terms) {
          const int i = plan.terms[t.term].state;
          worst += UpwindTerm(column[t.control_column[a]], dr[i], dl[i]);
        }
        best = std::min(best, worst);
      }
      split += best;
    }
    EXPECT_NEAR(split, dense, 1e-12) << "trial " << trial;
  }
}

TEST(SeparationTest, ExampleModelsDeclareTheirStructureTruthfully) {
  for (const char* name : {"double_integrator", "air3d", "linear_chain"}) {
    auto model = testing::ExampleModels().Create(name, {});
    ASSERT_TRUE(model.ok()) << model.status();
    const int n = (*model)->states().size();
    const int np = (*model)->controls().size();
    const int nq = (*model)->disturbances().size();
    std::vector<double> lo(n, -2), hi(n, 2);
    EXPECT_TRUE(CheckStructure(**model, lo, hi, std::vector<double>(np, -1),
                               std::vector<double>(np, 1), std::vector<double>(nq, -1),
                               std::vector<double>(nq, 1))
                    .ok())
        << name;
  }
}

// A model that lies about its structure is caught.
class Liar : public Dynamics {
 public:
  const std::vector<Variable>& states() const override { return s_; }
  const std::vector<Variable>& controls() const override { return c_; }
  const std::vector<Variable>& disturbances() const override { return c_; }
  void Evaluate(absl::Span<const double> x, absl::Span<const double> u, absl::Span<const double> v,
                absl::Span<double> dx) const override {
    dx[0] = u[0] * x[0] + v[0];
  }
  Structure structure() const override {
    Structure s;
    s.control = {{false}};
    s.disturbance = {{true}};
    s.state = {true};
    return s;
  }

 private:
  std::vector<Variable> s_ = {{"x", "1"}}, c_ = {{"u", "1"}};
};

TEST(SeparationTest, CheckStructureCatchesAWrongDeclaration) {
  Liar liar;
  const absl::Status s = CheckStructure(liar, {-1.0}, {1.0}, {-1.0}, {1.0}, {-1.0}, {1.0});
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("depends on control u"), absl::string_view::npos) << s;
}

}  // namespace
}  // namespace viab
