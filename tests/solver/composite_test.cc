// The composite kernel (solver/composite.h) on coupled_integrators split into its two parts:
// the spec's checks, a real solve of both parts, V = the largest part value, the HDF5 round
// trip, the soundness label, Feedback over the whole game and slices.
#include "solver/composite.h"

#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

#include "absl/strings/str_format.h"
#include "absl/strings/str_replace.h"
#include "gtest/gtest.h"
#include "solver/feedback.h"
#include "solver/kernel_io.h"
#include "solver/rollout.h"
#include "solver/slice.h"
#include "solver/solver.h"
#include "solver/verify.h"
#include "tests/solver/test_specs.h"

namespace viab {
namespace {

namespace fs = std::filesystem;
using testing::ExampleModels;
using testing::MustBuild;

// One part's spec (INNER by default): coupled_integrators_1 takes x2 in [lo, hi].
std::string PartJson(int part, int nodes, const std::string& algorithm, double x2_lo = -1,
                     double x2_hi = 1) {
  const std::string coupling =
      part == 1 ? absl::StrFormat(R"(, {"name": "x2", "lower": %g, "upper": %g, "count": 3})",
                                  x2_lo, x2_hi)
                : "";
  return absl::StrFormat(R"({
      "name": "part %d", "model": "coupled_integrators_%d",
      "axes": [{"name": "x%d", "lower": -1, "upper": 1, "nodes": %d},
               {"name": "y%d", "lower": -1, "upper": 1, "nodes": %d}],
      "controls": [{"name": "u%d", "lower": -1, "upper": 1, "count": 11}],
      "disturbances": [{"name": "v%d", "lower": %g, "upper": %g, "count": 2}%s],
      "solver": {"algorithm": "%s"}})",
                         part, part, part, nodes, part, nodes, part, part, part == 1 ? -0.3 : -0.5,
                         part == 1 ? 0.3 : 0.5, coupling, algorithm);
}

// The whole game with `parts` (JSON items).
std::string CompositeJson(const std::string& parts, const std::string& extra = "") {
  return absl::StrFormat(R"({
    "name": "coupled integrators, composite", "model": "coupled_integrators",
    "axes": [{"name": "x1", "lower": -1, "upper": 1, "nodes": 11},
             {"name": "y1", "lower": -1, "upper": 1, "nodes": 11},
             {"name": "x2", "lower": -1, "upper": 1, "nodes": 11},
             {"name": "y2", "lower": -1, "upper": 1, "nodes": 11}],
    "controls": [{"name": "u1", "lower": -1, "upper": 1, "count": 3},
                 {"name": "u2", "lower": -1, "upper": 1, "count": 3}],
    "disturbances": [{"name": "v1", "lower": -0.3, "upper": 0.3, "count": 2},
                     {"name": "v2", "lower": -0.5, "upper": 0.5, "count": 2}],
    "parts": [%s] %s})",
                         parts, extra);
}

std::string InnerPair(int nodes = 81) {
  return PartJson(1, nodes, "INNER") + ", " + PartJson(2, nodes, "INNER");
}

absl::Status BuildError(const std::string& json) {
  absl::StatusOr<viab::v1::ProblemSpec> spec = ParseSpecJson(json);
  if (!spec.ok()) return spec.status();
  return BuildProblem(*spec, ExampleModels()).status();
}

Kernel MustSolve(const Problem& p) {
  absl::StatusOr<Kernel> k = Solve(p);
  EXPECT_TRUE(k.ok()) << k.status();
  return *std::move(k);
}

// The composite of the inner pair, solved once for the tests of this file.
const Kernel& InnerComposite() {
  static const Kernel* k = new Kernel(MustSolve(MustBuild(CompositeJson(InnerPair()))));
  return *k;
}

std::vector<double> RandomState(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> any(-1.2, 1.2);  // outside the box too
  return {any(rng), any(rng), any(rng), any(rng)};
}

TEST(CompositeSpecTest, ErrorsNameTheField) {
  auto error = [](const std::string& json) { return std::string(BuildError(json).message()); };
  // A part's axis the whole game lacks (coupled_integrators_1's x1 in a whole game of x2 only
  // cannot be built here: the whole model is fixed, so rename through the model instead).
  EXPECT_NE(error(CompositeJson(absl::StrReplaceAll(InnerPair(),
                                                    {{"coupled_integrators_2", "double_integrator"},
                                                     {"\"x2\", \"lower\": -1, \"upper\": 1, "
                                                      "\"nodes\": 81",
                                                      "\"x\", \"lower\": -1, \"upper\": 1, "
                                                      "\"nodes\": 81"},
                                                     {"\"y2\"", "\"y\""},
                                                     {"\"u2\"", "\"u\""},
                                                     {"\"v2\"", "\"v\""}})))
                .find("parts[1].axes[0].name: 'x' is not an axis of the whole game"),
            std::string::npos);
  // A part's box beyond the whole one.
  EXPECT_NE(error(CompositeJson(absl::StrReplaceAll(
                      InnerPair(), {{R"("x2", "lower": -1, "upper": 1, "nodes")",
                                     R"("x2", "lower": -1, "upper": 1.5, "nodes")"}})))
                .find("parts[1].axes[0]: [-1, 1.5] m is not inside the whole game's box [-1, 1]"),
            std::string::npos);
  // An axis owned twice.
  EXPECT_NE(error(CompositeJson(InnerPair() + ", " + PartJson(2, 21, "INNER")))
                .find("parts[2].axes[0].name: x2 is owned by parts[1] already"),
            std::string::npos);
  // The whole game's solver says nothing about how the parts are solved.
  EXPECT_NE(error(CompositeJson(InnerPair(), R"(, "solver": {"algorithm": "INNER"})"))
                .find("solver: a composite's whole game takes only threads and memory_budget_mib"),
            std::string::npos);
  // A part with parts, and a part's own error prefixed by its index.
  EXPECT_NE(error(CompositeJson(absl::StrReplaceAll(
                      InnerPair(),
                      {{R"("solver": {"algorithm": "INNER"}})",
                        R"("solver": {"algorithm": "INNER"}, "parts": [{"model": "x"}]})"}})))
                .find("parts[0].parts: a part has no parts of its own"),
            std::string::npos);
  EXPECT_NE(
      error(CompositeJson(absl::StrReplaceAll(
                InnerPair(), {{R"("name": "u1", "lower": -1)", R"("name": "u1", "lower": 2)"}})))
          .find("parts[0].controls"),
      std::string::npos);
  // The whole game is its box: a model constraint there would cut the product unseen.
  std::ifstream in(std::string(VIAB_EXAMPLES_DIR) + "/air3d.json");
  std::stringstream air3d;
  air3d << in.rdbuf();
  absl::StatusOr<viab::v1::ProblemSpec> constrained = ParseSpecJson(air3d.str());
  ASSERT_TRUE(constrained.ok());
  constrained->clear_solver();  // (its own constraint is MODEL already)
  *constrained->add_parts() = *ParseSpecJson(PartJson(2, 21, "INNER"));
  EXPECT_NE(std::string(BuildProblem(*constrained, ExampleModels()).status().message())
                .find("constraint: a composite's whole game is constrained to its box"),
            std::string::npos);
  // The threads pass down to the parts.
  Problem p = MustBuild(CompositeJson(InnerPair(), R"(, "solver": {"threads": 1})"));
  ASSERT_EQ(p.parts.size(), 2u);
  EXPECT_EQ(p.parts[1].settings.threads, 1);
  EXPECT_EQ(p.parts[1].model_name, "coupled_integrators_2");
}

TEST(CompositeTest, ValueIsTheLargestPartValue) {
  const Kernel& k = InnerComposite();
  ASSERT_NE(k.composite, nullptr);
  ASSERT_EQ(k.composite->parts.size(), 2u);
  EXPECT_TRUE(k.values.empty());
  EXPECT_EQ(k.model, "coupled_integrators");
  EXPECT_EQ(k.grid.dims(), 4);
  // Each part solved alone from its own spec gives the same kernel.
  const Kernel a = MustSolve(MustBuild(PartJson(1, 81, "INNER")));
  const Kernel b = MustSolve(MustBuild(PartJson(2, 81, "INNER")));
  EXPECT_EQ(k.composite->parts[0].kernel.values, a.values);
  EXPECT_EQ(k.composite->parts[1].kernel.values, b.values);
  EXPECT_EQ(k.composite->parts[1].axes, (std::vector<int>{2, 3}));
  std::mt19937_64 rng(7);
  int inside = 0;
  for (int i = 0; i < 2000; ++i) {
    const std::vector<double> x = RandomState(rng);
    const double va = a.Value({x[0], x[1]}), vb = b.Value({x[2], x[3]});
    ASSERT_EQ(k.Value(x), std::max(va, vb)) << i;
    inside += k.Value(x) <= 0;
  }
  EXPECT_GT(inside, 20) << k.stats.description;  // the product is neither empty nor the box
  EXPECT_LT(inside, 1000);
  // The viable share is the product's; the iterations add up.
  EXPECT_DOUBLE_EQ(k.stats.kernel_fraction, a.stats.kernel_fraction * b.stats.kernel_fraction);
  EXPECT_EQ(k.stats.kernel_nodes, a.stats.kernel_nodes * b.stats.kernel_nodes);
  EXPECT_EQ(k.stats.iterations, a.stats.iterations + b.stats.iterations);
  EXPECT_NE(k.stats.description.find("part 1 coupled_integrators_2 (x2, y2; inner, inner"),
            std::string::npos)
      << k.stats.description;
}

TEST(CompositeTest, ProgressSaysWhichPart) {
  Problem p = MustBuild(CompositeJson(InnerPair(21)));
  std::vector<std::pair<uint32_t, std::string>> seen;
  uint64_t last = 0;
  SolveControl control;
  control.on_progress = [&](const Progress& pr) {
    if (seen.empty() || seen.back().first != pr.part) seen.push_back({pr.part, pr.part_model});
    EXPECT_EQ(pr.parts, 2u);
    EXPECT_GT(pr.iteration, last);  // the sweeps of all parts so far
    last = pr.iteration;
  };
  absl::StatusOr<Kernel> k = Solve(p, control);
  ASSERT_TRUE(k.ok()) << k.status();
  ASSERT_EQ(seen.size(), 2u);
  EXPECT_EQ(seen[0], std::make_pair(0u, std::string("coupled_integrators_1")));
  EXPECT_EQ(seen[1], std::make_pair(1u, std::string("coupled_integrators_2")));
  EXPECT_EQ(last, k->stats.iterations);
  // A single game's checkpoint does not resume a composite.
  const Kernel single = MustSolve(MustBuild(PartJson(1, 21, "INNER")));
  absl::Status s = Solve(p, {}, &single).status();
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("the checkpoint is a single game's"), std::string::npos) << s;
}

// Interrupted in its second part, a composite is a checkpoint of the parts done and the
// iterate (written and read as a file); resumed, it reaches the uninterrupted kernel exactly.
TEST(CompositeTest, InterruptedCheckpointResumesToTheSameKernel) {
  Problem p = MustBuild(CompositeJson(InnerPair()));
  const Kernel& whole = InnerComposite();
  std::atomic<bool> stop{false};
  int checkpoints = 0;
  SolveControl control;
  control.stop = &stop;
  control.on_progress = [&](const Progress& pr) {
    if (pr.part == 1 && pr.iteration >= whole.composite->parts[0].kernel.stats.iterations + 3) {
      stop = true;
    }
  };
  control.checkpoint_seconds = 1e-9;  // after every sweep
  control.on_checkpoint = [&](const Kernel& cp) {
    ++checkpoints;
    ASSERT_NE(cp.composite, nullptr);
    EXPECT_FALSE(cp.complete);
    EXPECT_EQ(cp.stats.soundness, Soundness::kNone);
    EXPECT_NE(cp.stats.soundness_note.find("a checkpoint"), std::string::npos);
  };
  absl::StatusOr<Kernel> cut = Solve(p, control);
  ASSERT_TRUE(cut.ok()) << cut.status();
  EXPECT_GT(checkpoints, 3);
  EXPECT_FALSE(cut->complete);
  ASSERT_EQ(cut->composite->parts.size(), 2u);
  EXPECT_TRUE(cut->composite->parts[0].kernel.complete);
  EXPECT_FALSE(cut->composite->parts[1].kernel.complete);
  EXPECT_NE(cut->stats.soundness_note.find("1 of 2 parts solved"), std::string::npos)
      << cut->stats.soundness_note;
  const fs::path path =
      fs::temp_directory_path() / ("viab_composite_cp_" + std::to_string(getpid()) + ".h5");
  ASSERT_TRUE(WriteKernel(*cut, path.string()).ok());
  absl::StatusOr<Kernel> read = ReadKernel(path.string());
  fs::remove(path);
  ASSERT_TRUE(read.ok()) << read.status();
  absl::StatusOr<Kernel> resumed = Solve(p, {}, &*read);
  ASSERT_TRUE(resumed.ok()) << resumed.status();
  EXPECT_TRUE(resumed->complete);
  EXPECT_EQ(resumed->stats.soundness, Soundness::kInner) << resumed->stats.soundness_note;
  for (int i = 0; i < 2; ++i) {
    EXPECT_EQ(resumed->composite->parts[i].kernel.values, whole.composite->parts[i].kernel.values);
  }
  // A checkpoint of other parts is refused, naming the part.
  Problem other =
      MustBuild(CompositeJson(PartJson(1, 81, "INNER") + ", " + PartJson(2, 61, "INNER")));
  const absl::Status refused = Solve(other, {}, &*read).status();
  EXPECT_EQ(refused.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(refused.message().find(
                "parts[1] (coupled_integrators_2): resume: checkpoint has another grid"),
            std::string::npos)
      << refused;
}

TEST(CompositeTest, LabelNeedsEveryPartInnerAndCoupledOverTheOthersBox) {
  const Kernel& k = InnerComposite();
  EXPECT_EQ(k.stats.soundness, Soundness::kInner) << k.stats.soundness_note;
  EXPECT_EQ(k.stats.soundness_note, "");
  std::vector<KernelPart> parts = k.composite->parts;
  EXPECT_EQ(LabelComposite(k, parts).soundness, Soundness::kInner);

  // The first part's coupling range narrower than the second part's box: not inner.
  Problem narrow = MustBuild(
      CompositeJson(PartJson(1, 81, "INNER", -0.5, 0.5) + ", " + PartJson(2, 81, "INNER")));
  const Kernel n = MustSolve(narrow);
  EXPECT_EQ(n.stats.soundness, Soundness::kNone);
  EXPECT_NE(n.stats.soundness_note.find("coupling range for x2, [-0.5, 0.5] m, does not contain "
                                        "parts[1]'s box [-1, 1]"),
            std::string::npos)
      << n.stats.soundness_note;
  // ... but a second part on a smaller box inside that range is again inner.
  const Kernel small = MustSolve(MustBuild(CompositeJson(
      PartJson(1, 81, "INNER", -0.5, 0.5) + ", " +
      absl::StrReplaceAll(PartJson(2, 81, "INNER"), {{R"("x2", "lower": -1, "upper": 1)",
                                                      R"("x2", "lower": -0.5, "upper": 0.5)"}}))));
  EXPECT_EQ(small.stats.soundness, Soundness::kInner) << small.stats.soundness_note;

  // A part without its claim (stopped early), or of the other class: none.
  std::vector<KernelPart> mixed = parts;
  mixed[1].kernel.stats.soundness = Soundness::kOuter;
  CompositeLabel l = LabelComposite(k, mixed);
  EXPECT_EQ(l.soundness, Soundness::kNone);
  EXPECT_NE(l.note.find("parts[0] inner, parts[1] outer"), std::string::npos) << l.note;
  // An unowned axis: nothing keeps it in the box.
  std::vector<KernelPart> one = {parts[0]};
  l = LabelComposite(k, one);
  EXPECT_EQ(l.soundness, Soundness::kNone);
  EXPECT_NE(l.note.find("no part keeps x2, y2 in its box"), std::string::npos) << l.note;
  // A part facing a smaller wind than the whole game: not inner.
  std::vector<KernelPart> calm = parts;
  calm[1].kernel.disturbances = CandidateSet({{-0.25, 0.25}});
  l = LabelComposite(k, calm);
  EXPECT_EQ(l.soundness, Soundness::kNone);
  EXPECT_NE(l.note.find("disturbance v2 ranges over [-0.25, 0.25], the whole game's over "
                        "[-0.5, 0.5]"),
            std::string::npos)
      << l.note;

  // Outer needs the coupling as the pilot's: the adversarial first part is no outer bracket.
  std::vector<KernelPart> outer = parts;
  for (KernelPart& p : outer) p.kernel.stats.soundness = Soundness::kOuter;
  l = LabelComposite(k, outer);
  EXPECT_EQ(l.soundness, Soundness::kNone);
  EXPECT_NE(l.note.find("takes the state x2 as a disturbance"), std::string::npos) << l.note;
  // With the coupling moved to its controls (covering the second part's box), it is outer.
  KernelPart& first = outer[0];
  first.kernel.control_variables.push_back(first.kernel.disturbance_variables.back());
  first.kernel.disturbance_variables.pop_back();
  first.kernel.controls = CandidateSet({first.kernel.controls.values(0), {-1, 0, 1}});
  first.kernel.disturbances = CandidateSet({first.kernel.disturbances.values(0)});
  EXPECT_EQ(LabelComposite(k, outer).soundness, Soundness::kOuter) << LabelComposite(k, outer).note;
  first.kernel.controls = CandidateSet({first.kernel.controls.values(0), {-0.5, 0.5}});
  EXPECT_EQ(LabelComposite(k, outer).soundness, Soundness::kNone);
}

TEST(CompositeTest, FileRoundTripKeepsPartsAndValues) {
  const Kernel& k = InnerComposite();
  const fs::path dir = fs::temp_directory_path() / ("viab_composite_" + std::to_string(getpid()));
  fs::create_directories(dir);
  const std::string path = (dir / "c.h5").string();
  ASSERT_TRUE(WriteKernel(k, path).ok());
  absl::StatusOr<Kernel> r = ReadKernel(path);
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_NE(r->composite, nullptr);
  ASSERT_EQ(r->composite->parts.size(), 2u);
  EXPECT_EQ(r->model, k.model);
  EXPECT_EQ(r->grid.dims(), 4);
  EXPECT_EQ(r->stats.soundness, Soundness::kInner);
  EXPECT_EQ(r->stats.description, k.stats.description);
  EXPECT_EQ(r->controls.all_values(), k.controls.all_values());
  for (int i = 0; i < 2; ++i) {
    const Kernel& a = k.composite->parts[i].kernel;
    const Kernel& b = r->composite->parts[i].kernel;
    EXPECT_EQ(a.values, b.values);
    EXPECT_EQ(a.model, b.model);
    EXPECT_EQ(a.name, b.name);
    EXPECT_EQ(b.stats.algorithm, AlgorithmKind::kInner);
    EXPECT_EQ(b.stats.soundness, Soundness::kInner);
    EXPECT_EQ(a.stats.description, b.stats.description);
    EXPECT_EQ(r->composite->parts[i].axes, k.composite->parts[i].axes);
  }
  std::mt19937_64 rng(11);
  for (int i = 0; i < 200; ++i) {
    const std::vector<double> x = RandomState(rng);
    ASSERT_EQ(r->Value(x), k.Value(x));
  }
  // The spec round-trips with its parts, and builds again.
  absl::StatusOr<viab::v1::ProblemSpec> spec = ParseSpecJson(r->spec_json);
  ASSERT_TRUE(spec.ok());
  EXPECT_EQ(spec->parts_size(), 2);
  // A composite with a part's values damaged is refused on writing, naming the part.
  Kernel bad = k;
  auto parts = std::make_shared<CompositeParts>(*k.composite);
  parts->parts[1].kernel.values[3] = std::nanf("");
  bad.composite = parts;
  absl::Status s = WriteKernel(bad, (dir / "bad.h5").string());
  EXPECT_NE(s.message().find("parts[1]: value: node 3"), std::string::npos) << s;
  EXPECT_FALSE(fs::exists(dir / "bad.h5"));
  fs::remove_all(dir);
}

// The whole 4-state game's OUTER kernel contains every true-kernel node, and the inner
// composite's viable set lies inside the true kernel: no node of the OUTER grid may be viable for
// the composite and outside OUTER (a cross-check of the label "inner" against the whole game).
TEST(CompositeTest, TheWholeGamesOuterKernelContainsTheInnerProduct) {
  const Kernel& k = InnerComposite();
  std::string whole = absl::StrReplaceAll(
      CompositeJson("{}"),
      {{R"("nodes": 11)", R"("nodes": 25)"}, {R"("count": 3)", R"("count": 5)"}});
  whole = absl::StrReplaceAll(whole, {{R"("parts": [{}])", R"("solver": {"algorithm": "OUTER"})"}});
  const Kernel outer = MustSolve(MustBuild(whole));
  ASSERT_EQ(outer.stats.soundness, Soundness::kOuter) << outer.stats.soundness_note;
  std::vector<double> x(4);
  int64_t inner_nodes = 0, outside_outer = 0;
  for (int64_t node = 0; node < outer.grid.size(); ++node) {
    outer.grid.Coordinates(node, absl::MakeSpan(x));
    if (k.Value(x) > 0) continue;
    ++inner_nodes;
    outside_outer += outer.values[node] > 0;
  }
  EXPECT_GT(inner_nodes, outer.grid.size() / 20);
  EXPECT_EQ(outside_outer, 0);
}

// INNER's certified strategy of an inner composite whose parts share one delta: each part's own
// certified command on its axes; from viable nodes every reached cell is viable, and flown by
// RK4 (the command held for delta) against random and held vertex winds, no start leaves.
TEST(CompositeTest, CertifiedStrategyIsEachPartsAndKeepsTheStateInside) {
  const std::string fixed =
      R"("solver": {"algorithm": "INNER", "time_step": "FIXED", "fixed_delta_s": 0.12})";
  Kernel k = MustSolve(MustBuild(CompositeJson(
      absl::StrReplaceAll(InnerPair(), {{R"("solver": {"algorithm": "INNER"})", fixed}}))));
  ASSERT_EQ(k.stats.soundness, Soundness::kInner) << k.stats.soundness_note;
  absl::StatusOr<std::unique_ptr<Dynamics>> whole = ExampleModels().Create(k.model, k.parameters);
  ASSERT_TRUE(whole.ok());
  FeedbackPolicy certified;
  certified.rule = FeedbackRule::kCertified;
  const std::vector<double> origin = {0, 0, 0, 0};
  // Without the parts' models (a kernel read from a file, not yet through a registry): refused,
  // by name.
  Kernel bare_kernel = k;
  auto bare_parts = std::make_shared<CompositeParts>(*k.composite);
  for (KernelPart& part : bare_parts->parts) part.model = nullptr;
  bare_kernel.composite = bare_parts;
  absl::StatusOr<FeedbackResult> bare =
      ComputeFeedback(bare_kernel, **whole, origin, 0.1, nullptr, nullptr, &certified);
  EXPECT_NE(bare.status().message().find("parts[0]'s model is not loaded"), std::string::npos)
      << bare.status();
  ASSERT_TRUE(AttachPartModels(k, ExampleModels()).ok());
  const std::vector<KernelPart>& parts = k.composite->parts;
  // Viable nodes of each part, paired up.
  std::vector<std::vector<double>> starts;
  std::mt19937_64 rng(3);
  std::vector<int64_t> viable[2];
  for (int i = 0; i < 2; ++i) {
    for (int64_t n = 0; n < parts[i].kernel.grid.size(); ++n) {
      if (parts[i].kernel.values[n] <= 0) viable[i].push_back(n);
    }
    ASSERT_FALSE(viable[i].empty());
  }
  for (int s = 0; s < 40; ++s) {
    std::vector<double> x(4), y(2);
    for (int i = 0; i < 2; ++i) {
      const std::vector<int64_t>& v = viable[i];
      parts[i].kernel.grid.Coordinates(v[rng() % v.size()], absl::MakeSpan(y));
      x[parts[i].axes[0]] = y[0];
      x[parts[i].axes[1]] = y[1];
    }
    starts.push_back(x);
  }
  for (const std::vector<double>& x : starts) {
    absl::StatusOr<FeedbackResult> r =
        ComputeFeedback(k, **whole, x, 0.1, nullptr, nullptr, &certified);
    ASSERT_TRUE(r.ok()) << r.status();
    EXPECT_LE(r->minmax, 0);       // every cell the parts' commands reach is viable
    for (int i = 0; i < 2; ++i) {  // the whole game's u_i is part i's own certified command
      const std::vector<double> xi = {x[parts[i].axes[0]], x[parts[i].axes[1]]};
      absl::StatusOr<FeedbackResult> own =
          ComputeFeedback(parts[i].kernel, *parts[i].model, xi, 0.1, nullptr, nullptr, &certified);
      ASSERT_TRUE(own.ok()) << own.status();
      EXPECT_EQ(r->u[i], own->u[0]);
    }
  }
  int flights = 0;
  for (const WindStrategy& wind : {WindStrategy{WindKind::kRandomVertices, 0, 0.5, 7},
                                   WindStrategy{WindKind::kHeldVertex, 3, 1, 1},
                                   WindStrategy{WindKind::kAdversary, 0, 1, 1}}) {
    for (size_t s = 0; s < starts.size(); s += 2) {
      RolloutOptions o;
      o.horizon = 10;
      o.policy = certified;
      o.wind = wind;
      o.record = false;
      absl::StatusOr<Rollout> f = Fly(k, **whole, starts[s], o);
      ASSERT_TRUE(f.ok()) << f.status();
      EXPECT_DOUBLE_EQ(f->tau, 0.12);
      EXPECT_FALSE(f->exit.left) << "start " << s << " left through " << ExitFaceName(k, f->exit)
                                 << " at " << f->exit.time << " s";
      ++flights;
    }
  }
  EXPECT_EQ(flights, 60);

  // VerifyKernel draws its starts on the product of the parts' grids and flies the certified
  // case too: no viable start leaks under it.
  VerifyOptions vo;
  vo.samples = 60;
  vo.horizon = 5;
  vo.threads = 2;
  absl::StatusOr<Verification> v = VerifyKernel(k, **whole, vo);
  ASSERT_TRUE(v.ok()) << v.status();
  int certified_cases = 0;
  for (const VerifyCase& c : v->cases) {
    EXPECT_EQ(c.viable_starts, 60) << c.policy << " " << c.wind;
    EXPECT_EQ(c.nonviable_starts, 60);
    if (c.policy != "certified") continue;
    ++certified_cases;
    EXPECT_EQ(c.leaks, 0) << c.wind;
  }
  EXPECT_EQ(certified_cases, 2 + 4);  // adversary, random, the 4 held vertices
  // The preset deltas differ: no certified case, and the note says why.
  absl::StatusOr<Verification> preset = VerifyKernel(InnerComposite(), **whole, vo);
  ASSERT_TRUE(preset.ok()) << preset.status();
  EXPECT_EQ(preset->cases.size(), 6u);
  EXPECT_NE(preset->note.find("no certified case"), std::string::npos) << preset->note;
}

TEST(CompositeTest, FeedbackUsesTheWholeGameAndSlicesTheWholeBox) {
  const Kernel& k = InnerComposite();
  absl::StatusOr<std::unique_ptr<Dynamics>> whole = ExampleModels().Create(k.model, k.parameters);
  ASSERT_TRUE(whole.ok());
  const Dynamics& model = **whole;
  const std::vector<double> x = {0.3, -0.2, -0.4, 0.1};
  const double tau = 0.1;
  absl::StatusOr<FeedbackResult> r = ComputeFeedback(k, model, x, tau);
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_EQ(r->u.size(), 2u);
  ASSERT_EQ(r->v.size(), 2u);
  EXPECT_EQ(r->value, k.Value(x));
  // Eq. (12) by hand over the joint candidates: min_u max_v V(x + tau f(x, u, v)).
  double best = 1e300;
  std::vector<double> u(2), v(2), f(4), y(4);
  for (int64_t a = 0; a < k.controls.size(); ++a) {
    k.controls.Combination(a, absl::MakeSpan(u));
    double worst = -1e300;
    for (int64_t b = 0; b < k.disturbances.size(); ++b) {
      k.disturbances.Combination(b, absl::MakeSpan(v));
      model.Evaluate(x, u, v, absl::MakeSpan(f));
      for (int i = 0; i < 4; ++i) y[i] = x[i] + tau * f[i];
      worst = std::max(worst, k.Value(y));
    }
    best = std::min(best, worst);
  }
  EXPECT_NEAR(r->minmax, best, 1e-12);
  FeedbackPolicy certified;
  certified.rule = FeedbackRule::kCertified;
  absl::StatusOr<FeedbackResult> c =
      ComputeFeedback(k, model, x, tau, nullptr, nullptr, &certified);
  // The parts' preset deltas differ (0.1281 and 0.1286 s): no one hold certifies both.
  EXPECT_EQ(c.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_NE(c.status().message().find("the parts' deltas differ"), std::string::npos) << c.status();

  absl::StatusOr<Slice> s = ExtractSlice(k, "x1", "x2", {{"y1", 0.0}, {"y2", 0.0}});
  ASSERT_TRUE(s.ok()) << s.status();
  ASSERT_EQ(s->x.size(), 11u);
  for (size_t iy = 0; iy < s->y.size(); ++iy) {
    for (size_t ix = 0; ix < s->x.size(); ++ix) {
      ASSERT_EQ(s->values[iy * s->x.size() + ix], k.Value({s->x[ix], 0.0, s->y[iy], 0.0}));
    }
  }
}

}  // namespace
}  // namespace viab
