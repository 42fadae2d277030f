// The reduced aircraft's sub-games (sim/reduced/sub_games.h): the same physics as the 7-state
// model on their components, their declared structure, their coupling's two modes.
#include "sim/reduced/sub_games.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "base/file.h"
#include "gtest/gtest.h"
#include "solver/composite.h"
#include "solver/discriminating_scheme.h"
#include "solver/feedback.h"
#include "solver/problem.h"
#include "solver/solver.h"
#include "tests/sim/aircraft_test_kernel.h"

namespace viab {
namespace {

// Table 1's box (h, V_K, gamma_K, chi_K, alpha_K, mu_K, delta_T), its commands
// (alpha_K,c, beta_K,c, mu_K,c, delta_T,c) and the wind box.
const std::vector<double> kXLo = {9955, 170, -5.2, -1.5, -3.9, -13, 70};
const std::vector<double> kXHi = {10045, 230, 5.2, 1.5, 14.9, 13, 110};
const std::vector<double> kULo = {-3, 0, -10, 80};
const std::vector<double> kUHi = {11.5, 0, 10, 100};
constexpr double kWind = 3;

std::unique_ptr<ReducedSubGame> Game(const SubGameLayout& layout, bool cooperative) {
  absl::StatusOr<std::unique_ptr<ReducedSubGame>> g =
      ReducedSubGame::Create(layout, {{"cooperative", cooperative ? 1.0 : 0.0}});
  EXPECT_TRUE(g.ok()) << g.status();
  return g.ok() ? *std::move(g) : nullptr;
}

double Uniform(std::mt19937& rng, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(rng);
}

// The sub-game's inputs for a 7-state (x, u, v): its states, its commands then (cooperative)
// the coupling states, the wind then (adversarial) the coupling states.
struct SubInputs {
  std::vector<double> x, u, v;
};
SubInputs Project(const ReducedSubGame& g, const std::vector<double>& x,
                  const std::vector<double>& u, const std::vector<double>& v) {
  SubInputs s;
  for (int i : g.layout().states) s.x.push_back(x[i]);
  for (int j : g.layout().controls) s.u.push_back(u[j]);
  s.v = v;
  for (int j : g.layout().coupling) (g.cooperative() ? s.u : s.v).push_back(x[j]);
  return s;
}

TEST(SubGamesTest, RatesEqualTheSevenStateModelsOnTheirComponents) {
  absl::StatusOr<std::unique_ptr<ReducedAircraft>> full = ReducedAircraft::Create({});
  ASSERT_TRUE(full.ok()) << full.status();
  std::mt19937 rng(25);
  for (const SubGameLayout& layout : ReducedSubGameLayouts()) {
    for (bool cooperative : {false, true}) {
      auto g = Game(layout, cooperative);
      ASSERT_NE(g, nullptr);
      ASSERT_EQ(g->states().size(), layout.states.size());
      ASSERT_EQ(g->controls().size(),
                layout.controls.size() + (cooperative ? layout.coupling.size() : 0));
      ASSERT_EQ(g->disturbances().size(), 3 + (cooperative ? 0 : layout.coupling.size()));
      for (int sample = 0; sample < 200; ++sample) {
        std::vector<double> x(7), u(4), v(3), f(7);
        for (int i = 0; i < 7; ++i) x[i] = Uniform(rng, kXLo[i], kXHi[i]);
        for (int j = 0; j < 4; ++j) u[j] = Uniform(rng, kULo[j], kUHi[j]);
        for (double& w : v) w = Uniform(rng, -kWind, kWind);
        (*full)->Evaluate(x, u, v, absl::MakeSpan(f));
        const SubInputs s = Project(*g, x, u, v);
        std::vector<double> fs(s.x.size());
        g->Evaluate(s.x, s.u, s.v, absl::MakeSpan(fs));
        for (size_t r = 0; r < layout.states.size(); ++r) {
          // Exactly: the sub-game evaluates the 7-state model (chi_K, which it sets to 0, and
          // the commands of other games enter none of its rates).
          EXPECT_EQ(fs[r], f[layout.states[r]])
              << layout.name << (cooperative ? " cooperative" : " adversarial") << ", rate of "
              << g->states()[r].name << ", sample " << sample;
        }
      }
    }
  }
}

// The per-rate state dependence the sub-games' structures are built from: a rate declared
// independent of a state does not change with it anywhere sampled.
TEST(SubGamesTest, RateDependenceOnStatesHolds) {
  absl::StatusOr<std::unique_ptr<ReducedAircraft>> full = ReducedAircraft::Create({});
  ASSERT_TRUE(full.ok()) << full.status();
  std::mt19937 rng(7);
  int declared = 0;
  for (int sample = 0; sample < 300; ++sample) {
    std::vector<double> x(7), u(4), v(3), f(7), g(7);
    for (int i = 0; i < 7; ++i) x[i] = Uniform(rng, kXLo[i], kXHi[i]);
    for (int j = 0; j < 4; ++j) u[j] = Uniform(rng, kULo[j], kUHi[j]);
    for (double& w : v) w = Uniform(rng, -kWind, kWind);
    (*full)->Evaluate(x, u, v, absl::MakeSpan(f));
    for (int j = 0; j < 7; ++j) {
      std::vector<double> y = x;
      y[j] = Uniform(rng, kXLo[j], kXHi[j]);
      (*full)->Evaluate(y, u, v, absl::MakeSpan(g));
      for (int i = 0; i < 7; ++i) {
        if (ReducedAircraft::RateDependsOnState(i, j)) {
          declared += f[i] != g[i];
          continue;
        }
        EXPECT_EQ(f[i], g[i]) << "rate " << i << " changes with state " << j;
      }
    }
  }
  EXPECT_GT(declared, 0);
}

TEST(SubGamesTest, DeclaredStructureHolds) {
  for (const SubGameLayout& layout : ReducedSubGameLayouts()) {
    for (bool cooperative : {false, true}) {
      auto g = Game(layout, cooperative);
      ASSERT_NE(g, nullptr);
      std::vector<double> xl, xh, ul, uh, vl(3, -kWind), vh(3, kWind);
      for (int i : layout.states) xl.push_back(kXLo[i]), xh.push_back(kXHi[i]);
      for (int j : layout.controls) ul.push_back(kULo[j]), uh.push_back(kUHi[j]);
      for (int j : layout.coupling) {
        (cooperative ? ul : vl).push_back(kXLo[j]);
        (cooperative ? uh : vh).push_back(kXHi[j]);
      }
      const absl::Status s = CheckStructure(*g, xl, xh, ul, uh, vl, vh, 300);
      EXPECT_TRUE(s.ok()) << layout.name << (cooperative ? " cooperative: " : " adversarial: ")
                          << s;
      // Its whole table at once (eq. 12's, the 7-state model's per disturbance row) is
      // Evaluate's, bit for bit.
      const absl::Status table = CheckEvaluateTable(*g, BoundsBox{xl, xh, ul, uh, vl, vh}, 100, 4);
      EXPECT_TRUE(table.ok()) << layout.name << ": " << table;
      // Its exact lags (where it owns the lag and the gain schedule's h and V_K) hold too.
      const absl::Status lags = CheckLinearLags(*g, BoundsBox{xl, xh, ul, uh, vl, vh}, 300);
      EXPECT_TRUE(lags.ok()) << layout.name << ": " << lags;
      int declared = 0;
      for (size_t r = 0; r < layout.states.size(); ++r) {
        double rate = 0;
        declared += g->LinearLag(static_cast<int>(r), xl, &rate) >= 0;
      }
      // longitudinal: alpha_K; fast, lateral, energy: the schedule's h or V_K is a coupling.
      EXPECT_EQ(declared, layout.name == "reduced_longitudinal" ? 1 : 0) << layout.name;
      // The commands hold their own lags as in the 7-state model.
      for (size_t c = 0; c < layout.controls.size(); ++c) {
        const int held = g->held_state(static_cast<int>(c));
        ASSERT_GE(held, 0) << layout.name << " control " << c;
        EXPECT_EQ(layout.states[held], g->full().held_state(layout.controls[c]));
      }
      EXPECT_EQ(g->held_state(static_cast<int>(layout.controls.size())), -1);
      EXPECT_EQ(g->affine_in_controls(), !cooperative);
    }
  }
}

TEST(SubGamesTest, ParametersAreChecked) {
  const SubGameLayout& lon = ReducedSubGameLayouts()[0];
  absl::StatusOr<std::unique_ptr<ReducedSubGame>> bad =
      ReducedSubGame::Create(lon, {{"cooperative", 0.5}});
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(std::string(bad.status().message()).find("parameters.cooperative"), std::string::npos)
      << bad.status();
  bad = ReducedSubGame::Create(lon, {{"coperative", 1}});
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(std::string(bad.status().message()).find("coperative"), std::string::npos);
  EXPECT_TRUE(ReducedSubGame::Create(lon, {{"gain_scale", 2}}).ok());
  // A layout that leaves out a state some owned rate depends on is refused.
  SubGameLayout broken = lon;
  broken.coupling.clear();  // gamma_K' depends on mu_K
  bad = ReducedSubGame::Create(broken, {});
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(std::string(bad.status().message()).find("mu_K"), std::string::npos) << bad.status();
}

// A small lateral game solved both ways: the adversarial INNER carries the inner claim, the
// cooperative OUTER none (f is not affine in the coupling it hands the pilot).
TEST(SubGamesTest, BracketsCarryTheirClaims) {
  for (const char* algorithm : {"INNER", "OUTER"}) {
    const bool outer = std::string(algorithm) == "OUTER";
    const std::string coupling = R"([{"name": "h", "lower": 9955, "upper": 10045, "count": 2},
      {"name": "V_K", "lower": 170, "upper": 230, "count": 2},
      {"name": "gamma_K", "lower": -5.2, "upper": 5.2, "count": 2},
      {"name": "alpha_K", "lower": -3.9, "upper": 14.9, "count": 2},
      {"name": "delta_T", "lower": 70, "upper": 110, "count": 2}])";
    const std::string wind = R"({"name": "u_W", "lower": -3, "upper": 3, "count": 2},
      {"name": "v_W", "lower": -3, "upper": 3, "count": 2},
      {"name": "w_W", "lower": -3, "upper": 3, "count": 2})";
    const std::string mu_c = R"({"name": "mu_K_c", "lower": -10, "upper": 10, "count": 2})";
    const std::string json =
        std::string(R"({"model": "reduced_lateral", "parameters": {"cooperative": )") +
        (outer ? "1" : "0") + R"(}, "axes": [
        {"name": "chi_K", "lower": -1.5, "upper": 1.5, "nodes": 12},
        {"name": "mu_K", "lower": -13, "upper": 13, "nodes": 12}],
      "controls": [)" +
        mu_c + (outer ? "," + coupling.substr(1, coupling.size() - 2) : "") +
        R"(], "disturbances": [)" + wind +
        (outer ? "" : "," + coupling.substr(1, coupling.size() - 2)) +
        R"(], "solver": {"algorithm": ")" + algorithm + R"(", "threads": 1}})";
    absl::StatusOr<v1::ProblemSpec> spec = ParseSpecJson(json);
    ASSERT_TRUE(spec.ok()) << spec.status() << json;
    absl::StatusOr<Problem> problem = BuildProblem(*spec, sim::Registry());
    ASSERT_TRUE(problem.ok()) << problem.status();
    absl::StatusOr<Kernel> kernel = Solve(*problem);
    ASSERT_TRUE(kernel.ok()) << kernel.status();
    EXPECT_EQ(kernel->stats.soundness, outer ? Soundness::kNone : Soundness::kInner) << algorithm;
  }
}

// examples/decomposed (written by its make_specs.py): every spec builds, names a sub-game, and
// takes the coupling adversarially for INNER and cooperatively for OUTER.
TEST(SubGamesTest, ShippedSpecsBuild) {
  int specs = 0;
  for (const auto& entry :
       std::filesystem::directory_iterator(std::string(VIAB_EXAMPLES_DIR) + "/decomposed")) {
    if (entry.path().extension() != ".json") continue;
    ++specs;
    const std::string path = entry.path().string();
    absl::StatusOr<std::string> json = base::ReadFile(path);
    ASSERT_TRUE(json.ok()) << json.status();
    absl::StatusOr<v1::ProblemSpec> spec = ParseSpecJson(*json);
    ASSERT_TRUE(spec.ok()) << path << ": " << spec.status();
    absl::StatusOr<Problem> problem = BuildProblem(*spec, sim::Registry());
    ASSERT_TRUE(problem.ok()) << path << ": " << problem.status();
    // A composite (its whole game the 7-state model) is checked part by part.
    std::vector<const Problem*> games = {&*problem};
    if (!problem->parts.empty()) {
      EXPECT_EQ(problem->model_name, "reduced_aircraft") << path;
      games.clear();
      for (const Problem& part : problem->parts) games.push_back(&part);
    }
    for (const Problem* p : games) {
      const auto* game = dynamic_cast<const ReducedSubGame*>(p->model.get());
      ASSERT_NE(game, nullptr) << path;
      EXPECT_EQ(game->cooperative(), p->settings.algorithm == AlgorithmKind::kOuter) << path;
    }
  }
  EXPECT_GE(specs, 12);
}

// The lateral and longitudinal sub-games as one composite kernel of the 7-state game (its
// spec is the shipped composite's at tiny grids): solved, labelled, V the largest part value,
// and Feedback over the 7-state model's joint candidates.
TEST(SubGamesTest, CompositeOfTheLateralAndLongitudinalGames) {
  absl::StatusOr<std::string> json =
      base::ReadFile(std::string(VIAB_EXAMPLES_DIR) + "/decomposed/composite_inner_coarse.json");
  ASSERT_TRUE(json.ok()) << json.status();
  absl::StatusOr<v1::ProblemSpec> spec = ParseSpecJson(*json);
  ASSERT_TRUE(spec.ok()) << spec.status();
  ASSERT_EQ(spec->parts_size(), 2);
  const int nodes[2][5] = {{24, 24}, {5, 5, 5, 5, 4}};
  for (int p = 0; p < 2; ++p) {
    for (int i = 0; i < spec->parts(p).axes_size(); ++i) {
      spec->mutable_parts(p)->mutable_axes(i)->set_nodes(nodes[p][i]);
    }
  }
  absl::StatusOr<Problem> problem = BuildProblem(*spec, sim::Registry());
  ASSERT_TRUE(problem.ok()) << problem.status();
  absl::StatusOr<Kernel> k = Solve(*problem);
  ASSERT_TRUE(k.ok()) << k.status();
  ASSERT_NE(k->composite, nullptr);
  const std::vector<KernelPart>& parts = k->composite->parts;
  ASSERT_EQ(parts.size(), 2u);
  EXPECT_EQ(parts[0].axes, (std::vector<int>{3, 5}));  // chi_K, mu_K
  EXPECT_EQ(parts[1].axes, (std::vector<int>{0, 1, 2, 4, 6}));
  // Both parts INNER with each coupling range the other game's box (Table 1's): inner.
  EXPECT_EQ(k->stats.soundness, Soundness::kInner) << k->stats.soundness_note;
  std::mt19937 rng(3);
  for (int sample = 0; sample < 300; ++sample) {
    std::vector<double> x(7);
    for (int i = 0; i < 7; ++i)
      x[i] = k->grid.axis(i).lower +
             Uniform(rng, -0.1, 1.1) * (k->grid.axis(i).upper - k->grid.axis(i).lower);
    const double lateral = parts[0].kernel.Value({x[3], x[5]});
    const double longitudinal = parts[1].kernel.Value({x[0], x[1], x[2], x[4], x[6]});
    ASSERT_EQ(k->Value(x), std::max(lateral, longitudinal)) << sample;
  }
  absl::StatusOr<std::unique_ptr<Dynamics>> model = sim::Registry().Create(k->model, k->parameters);
  ASSERT_TRUE(model.ok()) << model.status();
  std::vector<double> trim(7);
  for (int i = 0; i < 7; ++i) trim[i] = 0.5 * (k->grid.axis(i).lower + k->grid.axis(i).upper);
  absl::StatusOr<FeedbackResult> f = ComputeFeedback(*k, **model, trim, 0.2);
  ASSERT_TRUE(f.ok()) << f.status();
  EXPECT_EQ(f->u.size(), 4u);  // alpha_K,c, beta_K,c, mu_K,c, delta_T,c: the whole game's
  EXPECT_EQ(f->v.size(), 3u);
  EXPECT_EQ(f->value, k->Value(trim));

  // The cooperative (OUTER) parts carry no claim today, so neither does their composite.
  for (int p = 0; p < 2; ++p) {
    v1::ProblemSpec* part = spec->mutable_parts(p);
    (*part->mutable_parameters())["cooperative"] = 1;
    part->mutable_solver()->set_algorithm(v1::OUTER);
    // The coupling states become the pilot's (after its own commands).
    for (int i = 3; i < part->disturbances_size(); ++i)
      *part->add_controls() = part->disturbances(i);
    while (part->disturbances_size() > 3) part->mutable_disturbances()->RemoveLast();
  }
  problem = BuildProblem(*spec, sim::Registry());
  ASSERT_TRUE(problem.ok()) << problem.status();
  k = Solve(*problem);
  ASSERT_TRUE(k.ok()) << k.status();
  EXPECT_EQ(k->stats.soundness, Soundness::kNone);
  EXPECT_NE(k->stats.soundness_note.find("parts[0] none, parts[1] none"), std::string::npos)
      << k->stats.soundness_note;
}

// Node-local windows (solver.local_bounds): the lateral game under the quarter band around the
// trim, at 400^2, is empty with the one global window per axis (the largest spread anywhere,
// near |mu_K| = 13 deg) and non-empty with each node's own. Its certified strategy is checked
// by integrating the game itself, not by the solver's arithmetic: from viable nodes and the
// corners of their cells, u* held for delta against winds and coupling states at vertices and
// inside their boxes (some switching halfway) lands in a viable cell.
TEST(SubGamesTest, LocalWindowsFindTheLateralKernelAndItsStrategyHolds) {
  absl::StatusOr<std::string> json = base::ReadFile(std::string(VIAB_EXAMPLES_DIR) +
                                                    "/decomposed/lateral_inner_quarter_band.json");
  ASSERT_TRUE(json.ok()) << json.status();
  absl::StatusOr<v1::ProblemSpec> spec = ParseSpecJson(*json);
  ASSERT_TRUE(spec.ok()) << spec.status();
  for (auto& axis : *spec->mutable_axes()) axis.set_nodes(400);
  spec->mutable_solver()->set_threads(2);
  absl::StatusOr<Problem> global_problem = BuildProblem(*spec, sim::Registry());
  ASSERT_TRUE(global_problem.ok()) << global_problem.status();
  spec->mutable_solver()->set_local_bounds(true);
  absl::StatusOr<Problem> problem = BuildProblem(*spec, sim::Registry());
  ASSERT_TRUE(problem.ok()) << problem.status();
  absl::StatusOr<Kernel> global = Solve(*global_problem);
  absl::StatusOr<Kernel> local = Solve(*problem);
  ASSERT_TRUE(global.ok() && local.ok()) << global.status() << local.status();
  ASSERT_EQ(local->stats.soundness, Soundness::kInner) << local->stats.soundness_note;
  EXPECT_NE(local->stats.description.find("node-local windows"), std::string::npos);
  // Each node's windows are at most the global ones: the local kernel holds the global one.
  for (int64_t k = 0; k < local->grid.size(); ++k) {
    if (global->values[k] <= 0) {
      ASSERT_LE(local->values[k], 0.0f) << "node " << k;
    }
  }
  EXPECT_GT(local->stats.kernel_fraction, 0.3) << local->stats.description;
  EXPECT_LT(global->stats.kernel_fraction, local->stats.kernel_fraction / 2);
  EXPECT_LE(local->Value(std::vector<double>{0.0, 0.0}), 0.0) << "the trim is not viable";

  const Dynamics& model = *problem->model;
  absl::StatusOr<std::shared_ptr<const CertifiedStrategy>> strategy =
      CertifiedStrategy::Of(*local, model);
  ASSERT_TRUE(strategy.ok()) << strategy.status();
  const double delta = (*strategy)->delta();
  const CandidateSet& dist = problem->disturbances;
  const int nq = dist.components();
  std::mt19937 rng(25);
  auto wind = [&](bool vertex) {
    std::vector<double> v(nq);
    for (int k = 0; k < nq; ++k) {
      v[k] = vertex ? (rng() % 2 == 0 ? dist.lower(k) : dist.upper(k))
                    : Uniform(rng, dist.lower(k), dist.upper(k));
    }
    return v;
  };
  std::vector<int64_t> viable;
  for (int64_t k = 0; k < local->grid.size(); ++k) {
    if (local->values[k] <= 0) viable.push_back(k);
  }
  std::shuffle(viable.begin(), viable.end(), rng);
  viable.resize(std::min<size_t>(viable.size(), 300));
  const Grid& grid = local->grid;
  std::vector<double> x(2), y(2), k1(2), k2(2), k3(2), k4(2), tmp(2);
  int64_t flights = 0;
  for (int64_t node : viable) {
    grid.Coordinates(node, absl::MakeSpan(x));
    const CertifiedStrategy::Choice c = (*strategy)->At(model, local->values, x);
    ASSERT_EQ(c.flat, node);
    for (int corner = 0; corner < 5; ++corner) {
      for (int w = 0; w < 12; ++w) {
        const std::vector<double> first = wind(w < 8), second = w % 3 == 0 ? wind(true) : first;
        for (int i = 0; i < 2; ++i) {
          const double side = corner == 4 ? 0.0 : ((corner >> i) & 1 ? 0.4999 : -0.4999);
          y[i] = x[i] + side * grid.spacing(i);
        }
        constexpr int kSteps = 20;
        const double dt = delta / kSteps;
        for (int s = 0; s < kSteps; ++s) {
          const std::vector<double>& v = s < kSteps / 2 ? first : second;
          auto f = [&](const std::vector<double>& at, std::vector<double>& out) {
            model.Evaluate(at, c.u, v, absl::MakeSpan(out));
          };
          f(y, k1);
          for (int i = 0; i < 2; ++i) tmp[i] = y[i] + dt / 2 * k1[i];
          f(tmp, k2);
          for (int i = 0; i < 2; ++i) tmp[i] = y[i] + dt / 2 * k2[i];
          f(tmp, k3);
          for (int i = 0; i < 2; ++i) tmp[i] = y[i] + dt * k3[i];
          f(tmp, k4);
          for (int i = 0; i < 2; ++i) y[i] += dt / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
        }
        int idx[2];
        for (int i = 0; i < 2; ++i) {
          ASSERT_LE(y[i], grid.axis(i).upper) << "node " << node << " leaves the box";
          ASSERT_GE(y[i], grid.axis(i).lower) << "node " << node << " leaves the box";
          idx[i] = static_cast<int>(std::lround((y[i] - grid.axis(i).lower) / grid.spacing(i)));
        }
        ASSERT_LE(local->values[grid.Flatten(idx)], 0.0f)
            << "node " << node << " (" << x[0] << ", " << x[1] << ") lands at (" << y[0] << ", "
            << y[1] << ")";
        ++flights;
      }
    }
  }
  EXPECT_EQ(flights, 300 * 5 * 12);
}

}  // namespace
}  // namespace viab
