// The study module. The state classifier (study/classifier.hpp) on synthetic runs whose state is
// known by construction: steady, growing fast, growing slowly (the marginal case of a short run),
// noisy, held at fixed N, blocked inflow, lost grains, too short; and the error it gives the
// growth, checked for coverage over many noisy realisations; the bisection on synthetic models of
// the state against D; the sweep's plan and records.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "coarsegrain/h5md_reader.hpp"
#include "dem/scene.hpp"
#include "study/bisection.hpp"
#include "study/classifier.hpp"
#include "study/run_analysis.hpp"
#include "study/sweep_plan.hpp"
#include "study/sweep_record.hpp"
#include "tests/shell_command.hpp"

using namespace granflow;
using namespace granflow::study;

namespace {

// A run of `duration` s at inflow `in` /s: the count N0 + growth t plus Gaussian noise of sd
// `noise` grains (independent per sample, every `dt` s); outflow events at in - growth /s,
// evenly spaced; the inserted count at `in` /s.
RunSeries synthetic(double duration, double in, double growth, double noise, unsigned seed = 1,
                    double dt = 0.01) {
  RunSeries r;
  r.duration_s = duration;
  r.target_inflow_per_s = in;
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  for (double t = 0; t <= duration + 1e-12; t += dt) {
    r.count_time_s.push_back(t);
    r.count.push_back(500 + growth * t + noise * g(rng));
    r.inserted_time_s.push_back(t);
    r.inserted.push_back(in * t);
    r.queue_time_s.push_back(t);
    r.queue.push_back(0);
  }
  const double out = in - growth;
  if (out > 0)
    for (double t = 0.5 / out; t < duration; t += 1 / out) r.outflow_time_s.push_back(t);
  return r;
}

}  // namespace

TEST(Classifier, SteadyCountWithMatchingOutflowIsDilute) {
  const auto c = classify(synthetic(2, 3000, 0, 10), ClassifierRule{});
  EXPECT_EQ(c.state, FlowState::dilute) << c.reason;
  EXPECT_NEAR(c.outflow.value, 3000, 10);  // evenly spaced events: the block rates are exact
  EXPECT_NEAR(c.inflow.value, 3000, 1e-6);
  EXPECT_DOUBLE_EQ(c.window_from_s, 1.0);
}

TEST(Classifier, FastGrowthIsDense) {
  const auto c = classify(synthetic(2, 3000, 2500, 10), ClassifierRule{});
  EXPECT_EQ(c.state, FlowState::dense) << c.reason;
  EXPECT_NEAR(c.growth.value, 2500, 5 * c.growth.error + 1);
}

TEST(Classifier, TheMarginalShortRunIsNotCalledDilute) {
  // Issue 13: a 2 s run growing by ~300 /s with 2600 /s out of 3000. With a quiet count that
  // is dense; with a count as noisy as a pile's (sd 60 grains) it must not be called dilute.
  const auto quiet = classify(synthetic(2, 3000, 300, 5), ClassifierRule{});
  EXPECT_EQ(quiet.state, FlowState::dense) << quiet.reason;
  for (unsigned seed = 1; seed <= 20; ++seed) {
    const auto noisy = classify(synthetic(2, 3000, 300, 60, seed), ClassifierRule{});
    EXPECT_NE(noisy.state, FlowState::dilute) << "seed " << seed << ": " << noisy.reason;
  }
}

TEST(Classifier, SlowGrowthInsideTheToleranceIsNotDenseAndNoiseLeavesItUndecided) {
  // 30 /s is half the tolerance (0.02 x 3000): never dense; undecided when the error does not
  // place it inside the tolerance, and undecided too when it does but the growth is clearly
  // above zero (sitting 21: a run growing at 26 +- 2 /s at 5 s filled the channel by 11 s).
  const auto clean = classify(synthetic(10, 3000, 30, 2), ClassifierRule{});
  EXPECT_EQ(clean.state, FlowState::undecided) << clean.reason;
  EXPECT_NE(clean.reason.find("filling slowly"), std::string::npos) << clean.reason;
  EXPECT_NE(clean.reason.find("longer run"), std::string::npos) << clean.reason;
  const auto noisy = classify(synthetic(1, 3000, 30, 80), ClassifierRule{});
  EXPECT_EQ(noisy.state, FlowState::undecided) << noisy.reason;
  EXPECT_NE(noisy.reason.find("longer run"), std::string::npos) << noisy.reason;
  // A count that falls as slowly is a pile draining: the exit passes more than comes in.
  const auto draining = classify(synthetic(10, 3000, -30, 2), ClassifierRule{});
  EXPECT_EQ(draining.state, FlowState::dilute) << draining.reason;
  // 5 /s, measured to 0.1 /s, is below the drift D = 0.0025 x 3000 = 7.5 /s allowed a steady
  // pile; with no drift allowed it is filling.
  const auto drifting = classify(synthetic(10, 3000, 5, 2), ClassifierRule{});
  EXPECT_EQ(drifting.state, FlowState::dilute) << drifting.reason;
  ClassifierRule strict;
  strict.drift_fraction = 0;
  const auto strictly = classify(synthetic(10, 3000, 5, 2), strict);
  EXPECT_EQ(strictly.state, FlowState::undecided) << strictly.reason;
  EXPECT_NE(strictly.reason.find("filling slowly"), std::string::npos) << strictly.reason;
}

TEST(Classifier, ASteadyCountIsRarelyTakenForASlowlyFillingOne) {
  // Growth zero, noise independent per sample: the one-sided test G > 3 s_G with 8 degrees of
  // freedom fires in 0.85% of realisations (Student t); of 400, 3.4 expected, more than 12 has
  // a Poisson probability below 1e-4 and would mean an error estimate too small.
  int filling = 0, dilute = 0;
  for (int k = 0; k < 400; ++k) {
    const auto c = classify(synthetic(2, 3000, 0, 10, 1000 + k), ClassifierRule{});
    dilute += c.state == FlowState::dilute;
    filling += c.reason.find("filling slowly") != std::string::npos;
  }
  EXPECT_LE(filling, 12);
  EXPECT_EQ(dilute + filling, 400);
}

TEST(Classifier, TheGrowthErrorCoversTheTrueGrowth) {
  // 400 realisations of a count with independent noise: the true growth lies within 2 standard
  // errors in about 93% of them for 8 degrees of freedom (Student t, two-sided 2.0: 0.919); the
  // band 0.86-0.97 fails an error too small or too large by about 25%.
  const ClassifierRule rule;
  int inside = 0;
  const int n = 400;
  for (int k = 0; k < n; ++k) {
    const auto c = classify(synthetic(2, 3000, 200, 40, 100 + k), rule);
    inside += std::abs(c.growth.value - 200) < 2 * c.growth.error;
  }
  const double coverage = static_cast<double>(inside) / n;
  EXPECT_GT(coverage, 0.86);
  EXPECT_LT(coverage, 0.97);
}

TEST(Classifier, FixedNReachedIsDenseOnlyWithATallPile) {
  RunSeries r = synthetic(2, 3000, 0, 0);
  r.fixed_n = 500;
  r.pile_height_m = 0.08;
  const auto tall = classify(r, ClassifierRule{});
  EXPECT_EQ(tall.state, FlowState::dense) << tall.reason;
  ASSERT_TRUE(tall.fixed_n_reached_s.has_value());
  EXPECT_DOUBLE_EQ(*tall.fixed_n_reached_s, 0.0);
  r.pile_height_m = 0.01;
  const auto low = classify(r, ClassifierRule{});
  EXPECT_EQ(low.state, FlowState::undecided) << low.reason;
  EXPECT_NE(low.reason.find("fixed N = 500"), std::string::npos) << low.reason;
}

namespace {
// The count stays, 1000 /s leave, the rest of the 3000 /s queue up at the insertion band.
RunSeries blocked_inflow() {
  RunSeries r = synthetic(2, 3000, 0, 3);
  r.outflow_time_s.clear();
  for (double t = 0.0005; t < 2; t += 1e-3) r.outflow_time_s.push_back(t);
  for (std::size_t i = 0; i < r.queue.size(); ++i) r.queue[i] = 2000 * r.queue_time_s[i];
  for (std::size_t i = 0; i < r.inserted.size(); ++i) r.inserted[i] = 1000 * r.inserted_time_s[i];
  return r;
}
}  // namespace

TEST(Classifier, ABlockedInflowWithLowOutflowIsDense) {
  // The channel is full (no pile height measured: the queue alone tells).
  const RunSeries r = blocked_inflow();
  const auto c = classify(r, ClassifierRule{});
  EXPECT_EQ(c.state, FlowState::dense) << c.reason;
  EXPECT_NE(c.reason.find("cannot place"), std::string::npos) << c.reason;
}

// The same blocked inflow with a low pile over the exit: the insertion band cannot take the
// rate (a narrow channel at v0 = 0), so the exit's state is unknown, not dense.
TEST(Classifier, ABlockedInflowOverALowPileIsUndecided) {
  RunSeries r = blocked_inflow();
  r.pile_height_m = 0.012;
  const auto c = classify(r, ClassifierRule{});
  EXPECT_EQ(c.state, FlowState::undecided) << c.reason;
  EXPECT_NE(c.reason.find("the insertion band, not the exit, limits the flow"), std::string::npos)
      << c.reason;
  r.pile_height_m = 0.08;  // a pile up to the band: dense
  EXPECT_EQ(classify(r, ClassifierRule{}).state, FlowState::dense);
}

TEST(Classifier, ASteadyCountWhoseOutflowMissesTheInflowIsUndecided) {
  // Half the grains leave the channel other than through the exit: the count is steady, but
  // what comes in does not go out, and the run is not called dilute.
  RunSeries r = synthetic(2, 3000, 0, 3);
  r.outflow_time_s.clear();
  for (double t = 1.0 / 3000; t < 2; t += 1.0 / 1500) r.outflow_time_s.push_back(t);
  const auto c = classify(r, ClassifierRule{});
  EXPECT_EQ(c.state, FlowState::undecided) << c.reason;
  EXPECT_NE(c.reason.find("grains lost"), std::string::npos) << c.reason;
}

TEST(Classifier, AWindowWithTooFewSamplesIsUndecided) {
  const auto c = classify(synthetic(0.2, 3000, 2500, 1, 1, 0.02), ClassifierRule{});
  EXPECT_EQ(c.state, FlowState::undecided) << c.reason;
  EXPECT_NE(c.reason.find("count_interval_s"), std::string::npos) << c.reason;
}

TEST(Classifier, BadRulesAreRefusedByName) {
  ClassifierRule r;
  r.z = -1;
  EXPECT_THROW(check_rule(r), std::invalid_argument);
  r = {};
  r.window_start_fraction = 1;
  try {
    check_rule(r);
    FAIL() << "window start 1 accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("[0, 1)"), std::string::npos) << e.what();
  }
  r = {};
  r.drift_fraction = r.growth_tolerance_fraction;  // a drift as large as T: dense by drift
  try {
    check_rule(r);
    FAIL() << "drift = tolerance accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("drift 0.02: allowed [0, growth tolerance 0.02)"),
              std::string::npos)
        << e.what();
  }
}

TEST(SweepPlan, RangesIncludeTheirLastValueAndListsKeepTheirOrder) {
  const auto v = parse_variation("channel.exit_width_m=0.012:0.002:0.026");
  ASSERT_EQ(v.values.size(), 8u);
  EXPECT_EQ(v.values.front(), "0.012");
  EXPECT_EQ(v.values.back(), "0.026");
  EXPECT_EQ(v.values[3], "0.018");
  const auto s = parse_variation("inflow.speed_m_s=4,0,2");
  EXPECT_EQ(s.values, (std::vector<std::string>{"4", "0", "2"}));
  const auto points = plan_sweep({v, s}, 7, 2);
  ASSERT_EQ(points.size(), 8u * 3 * 2);
  EXPECT_EQ(points[0].label(), "exit_width_m-0.012_speed_m_s-4_seed-7");
  EXPECT_EQ(points[1].seed, 8u);
  EXPECT_EQ(points[2].varied[1].second, "0");  // the last --vary varies fastest
  EXPECT_EQ(points[6].varied[0].second, "0.014");
  EXPECT_EQ(points[0].overrides(), (std::vector<std::string>{"channel.exit_width_m=0.012",
                                                             "inflow.speed_m_s=4", "run.seed=7"}));
}

TEST(SweepPlan, BadSpecificationsAreRefused) {
  for (const char* bad :
       {"exit=1,2", "channel.exit_width_m", "channel.exit_width_m=", "channel.exit_width_m=1:0:2",
        "channel.exit_width_m=2:1:1", "channel.exit_width_m=1:2", "channel.exit_width_m=1,,2",
        "channel.exit_width_m=1,1", "channel.exit_width_m=0:1e-9:1", "channel.exit_width_m=a:1:2"})
    EXPECT_THROW(parse_variation(bad), SceneError) << bad;
  const auto v = parse_variation("channel.exit_width_m=1,2");
  EXPECT_THROW(plan_sweep({v, v}, 1, 1), SceneError);
  EXPECT_THROW(plan_sweep({parse_variation("run.seed=1,2")}, 1, 1), SceneError);
  EXPECT_THROW(plan_sweep({v}, 1, 0), SceneError);
}

TEST(SweepPlan, TheSceneKeyFollowsThePhysicsAndNotTheOutputName) {
  const Scene a = load_scene("", {"output.file=a.h5"});
  const Scene b = load_scene("", {"output.file=b.h5"});
  const Scene c = load_scene("", {"channel.exit_width_m=0.02"});
  const Scene d = load_scene("", {"run.checkpoint_interval_s=1", "run.progress_interval_s=5"});
  EXPECT_EQ(scene_key(a), scene_key(b));
  EXPECT_EQ(scene_key(a), scene_key(d));
  EXPECT_NE(scene_key(a), scene_key(c));
  EXPECT_EQ(hex_key(0x1234).size(), 16u);
  EXPECT_EQ(hex_key(0x1234), "0000000000001234");
  // FNV-1a against its published test vectors (Fowler, Noll, Vo): the empty input gives the
  // offset basis.
  EXPECT_EQ(fnv1a_64(""), 0xcbf29ce484222325ull);
  EXPECT_EQ(fnv1a_64("a"), 0xaf63dc4c8601ec8cull);
  EXPECT_EQ(fnv1a_64("foobar"), 0x85944171f73967e8ull);
  EXPECT_EQ(fnv1a_64("bar", fnv1a_64("foo")), fnv1a_64("foobar"));
  // A scene with no keys is keyed by the version line alone.
  Scene empty;
  EXPECT_EQ(scene_key(empty),
            fnv1a_64("scene_key_version=" + std::to_string(kSceneKeyVersion) + "\n"));
}

// The automatic time step is part of the resolved scene, so of the key: a softer contact gives
// another dt, and the key changes with it even though no key naming dt was set.
TEST(SweepPlan, TheAutomaticTimeStepIsPartOfTheKey) {
  const Scene a = load_scene("", {});
  const Scene b = load_scene("", {"contact.stiffness_scale=100"});
  EXPECT_NE(a.values.at("run.dt_s"), b.values.at("run.dt_s"));
  EXPECT_NE(a.values.at("run.dt_s").find("# auto"), std::string::npos);
  EXPECT_NE(scene_key(a), scene_key(b));
}

TEST(SweepRecord, ARecordReadsBackExactly) {
  PointRecord r;
  r.name = "exit_width_m-0.014_seed-1_0123abcd";
  r.scene_key = "0123abcd0123abcd";
  r.varied = {{"channel.exit_width_m", "0.014"}, {"inflow.speed_m_s", "2"}};
  r.seed = 3;
  r.state = "dense";
  r.reason = "the count grows at 412 +- 35 /s, above 60 /s";
  r.outflow_per_s = 2588.123456789012345;
  r.growth_stderr_per_s = 1.0 / 3.0;
  r.pile_height_m = -1;
  r.steps = 123456789012;
  r.trajectory = "";
  r.scene_key_version = kSceneKeyVersion;
  r.rule = describe_rule(ClassifierRule{});
  const std::string path = granflow::testing::scratch_path("classifier", "a.row");
  write_record(path, r);
  const PointRecord b = read_record(path);
  EXPECT_EQ(b.scene_key, r.scene_key);
  EXPECT_EQ(b.scene_key_version, kSceneKeyVersion);
  EXPECT_EQ(b.name, r.name);
  EXPECT_EQ(b.varied, r.varied);
  EXPECT_EQ(b.seed, 3u);
  EXPECT_EQ(b.reason, r.reason);
  EXPECT_EQ(b.outflow_per_s, r.outflow_per_s);
  EXPECT_EQ(b.growth_stderr_per_s, r.growth_stderr_per_s);
  EXPECT_EQ(b.pile_height_m, -1);
  EXPECT_EQ(b.steps, r.steps);
  EXPECT_EQ(b.trajectory, "");
  EXPECT_EQ(b.rule, r.rule);
}

namespace {

// A model of the state against the exit: dense below dc, dilute above dc + band, undecided in
// between (the marginal runs); the bisection is driven as granflow critical drives it.
Bisection search(double dc, double band, double lo, double hi, double tol) {
  Bisection b(lo, hi, tol, 1e-5);
  for (int guard = 0; guard < 100; ++guard) {
    const auto values = b.wanted();
    if (values.empty()) break;
    for (double v : values)
      b.record(v, v < dc           ? FlowState::dense
                  : v >= dc + band ? FlowState::dilute
                                   : FlowState::undecided);
  }
  return b;
}

}  // namespace

TEST(Bisection, ConvergesOnASharpTransitionWithinTheTolerance) {
  for (double dc : {0.0131, 0.0187, 0.02005, 0.0299}) {
    const Bisection b = search(dc, 0, 0.012, 0.030, 0.0005);
    ASSERT_TRUE(b.converged()) << dc;
    EXPECT_LE(b.dense_value(), dc) << dc;
    EXPECT_GE(b.dilute_value(), dc) << dc;
    EXPECT_LE(b.half_width(), 0.00025 + 1e-12) << dc;
    // Two ends, then ceil(log2(18 mm / 0.5 mm)) = 6 halvings (a grid of 10 um adds at most one).
    EXPECT_LE(b.runs(), 2 + 7) << dc;
  }
}

// A bracket exactly the tolerance wide is within it, whatever the rounding of its grid
// multiples: the 3D study's search (5, 6) mm at 0.5 mm, its midpoint 1e-5 x 550 =
// 0.0055000000000000005 m, ran a 5.25 mm point its tolerance did not ask for.
TEST(Bisection, ABracketAsWideAsTheToleranceIsWithinIt) {
  Bisection b(0.005, 0.006, 0.0005, 1e-5);
  b.record(0.005, FlowState::dense);
  b.record(0.006, FlowState::dilute);
  const auto mid = b.wanted();
  ASSERT_EQ(mid.size(), 1u);
  ASSERT_GT(std::abs(mid[0] - 0.005), 0.0005);  // the rounding this test is about
  b.record(mid[0], FlowState::dilute);
  EXPECT_TRUE(b.converged());
  EXPECT_TRUE(b.wanted().empty());
  EXPECT_EQ(b.runs(), 3);
}

// A search whose tolerance is its bracket's width runs the two ends and no midpoint, and its
// estimate is their middle (`critical` on a bracket that earlier points narrowed).
TEST(Bisection, ABracketGivenAsWideAsTheToleranceRunsItsEndsOnly) {
  Bisection b(0.0045, 0.00475, 0.00025, 1e-5);
  const auto ends = b.wanted();
  ASSERT_EQ(ends.size(), 2u);
  b.record(0.0045, FlowState::dense);
  b.record(0.00475, FlowState::dilute);
  EXPECT_TRUE(b.wanted().empty());
  EXPECT_TRUE(b.converged());
  EXPECT_EQ(b.runs(), 2);
  EXPECT_NEAR(b.estimate(), 0.004625, 1e-12);
}

TEST(Bisection, AnInflowSearchHasItsDenseEndAbove) {
  // Critical inflow Q_c = 4321 /s: inflows above are dense.
  Bisection b(8000, 1000, 50, 1);
  for (int guard = 0; guard < 100; ++guard) {
    const auto values = b.wanted();
    if (values.empty()) break;
    for (double v : values) b.record(v, v > 4321 ? FlowState::dense : FlowState::dilute);
  }
  ASSERT_TRUE(b.converged());
  EXPECT_NEAR(b.estimate(), 4321, 25);
  EXPECT_EQ(std::fmod(b.dense_value(), 1.0), 0.0);  // on the grid
}

// A band of undecided states (the marginal runs of 19-21 mm here) no longer ends the search at
// its first undecided midpoint: both sides of the band are bisected to the tolerance, so the
// final bracket [last dense, first dilute] is the band widened by at most a tolerance a side.
TEST(Bisection, AnUndecidedBandIsBracketedToTheToleranceOnBothSides) {
  for (double dc : {0.0131, 0.019, 0.0243}) {
    const double band = 0.002, tol = 0.0005;
    const Bisection b = search(dc, band, 0.012, 0.030, tol);
    ASSERT_TRUE(b.converged()) << dc;
    EXPECT_FALSE(b.ended_stopped());
    ASSERT_TRUE(b.has_undecided_band()) << dc;
    EXPECT_LT(b.dense_value(), dc) << dc;
    EXPECT_GE(b.dilute_value(), dc + band) << dc;
    EXPECT_GE(b.band_near_dense(), dc) << dc;
    EXPECT_LT(b.band_near_dilute(), dc + band) << dc;
    EXPECT_LE(b.band_near_dense() - b.dense_value(), tol * (1 + 1e-9)) << dc;
    EXPECT_LE(b.dilute_value() - b.band_near_dilute(), tol * (1 + 1e-9)) << dc;
    EXPECT_GE(b.band_runs(), 1);
    // The estimate is the bracket's middle; its half-width holds the band.
    EXPECT_NEAR(b.estimate(), 0.5 * (b.dense_value() + b.dilute_value()), 1e-15);
    EXPECT_GE(2 * b.half_width(), band - 1e-12);
    // Two ends, the halvings to the band, then at most ceil(log2(band side / tol)) + 1 a side.
    EXPECT_LE(b.runs(), 2 + 7 + 2 * 4) << dc;
  }
}

// A point on the wrong side of an undecided one (dilute below it, dense above: the marginal
// zone is not monotone) widens the band; it never moves an end past the band.
TEST(Bisection, AWrongSidedPointInsideTheBracketWidensTheBand) {
  Bisection b(0.012, 0.030, 0.0005, 1e-5);
  b.record(0.012, FlowState::dense);
  b.record(0.030, FlowState::dilute);
  ASSERT_EQ(b.wanted(), std::vector<double>{0.021});
  b.record(0.021, FlowState::undecided);
  ASSERT_EQ(b.wanted(), std::vector<double>{0.0165});  // towards the dense end first
  b.record(0.0165, FlowState::dilute);                 // dilute below an undecided point
  EXPECT_TRUE(b.has_undecided_band());
  EXPECT_EQ(b.band_near_dense(), 0.0165);
  EXPECT_EQ(b.dense_value(), 0.012);
  EXPECT_EQ(b.dilute_value(), 0.030);
  EXPECT_EQ(b.band_runs(), 2);
}

// A midpoint the stability guard stopped ends the search as an undecided one does (the bracket
// around it stands) and says it was stopped; a stopped end is reported as stopped, with no
// advice to move it.
TEST(Bisection, AGuardStopEndsTheSearchAndIsNamed) {
  Bisection b(0.012, 0.030, 0.0005, 1e-5);
  b.record(0.012, FlowState::dense);
  b.record(0.030, FlowState::dilute);
  ASSERT_EQ(b.wanted(), std::vector<double>{0.021});
  b.record(0.021, FlowState::stopped, "overlap 0.0502 R");
  EXPECT_TRUE(b.ended_stopped());
  EXPECT_FALSE(b.has_undecided_band());
  EXPECT_FALSE(b.failed());
  EXPECT_TRUE(b.wanted().empty());
  EXPECT_EQ(b.dense_value(), 0.012);
  EXPECT_EQ(b.dilute_value(), 0.030);
  Bisection end(0.012, 0.030, 0.0005, 1e-5);
  end.record(0.012, FlowState::stopped, "overlap 0.0502 R");
  EXPECT_TRUE(end.failed());
  EXPECT_NE(end.failure().find("dense end 0.012 was stopped by the stability guard (overlap"),
            std::string::npos)
      << end.failure();
  EXPECT_EQ(end.failure().find("move it"), std::string::npos) << end.failure();
}

TEST(Bisection, EndsThatDoNotComeOutAsExpectedAreReported) {
  const Bisection low = search(0.011, 0, 0.012, 0.030, 0.0005);  // the "dense" end is dilute
  EXPECT_TRUE(low.failed());
  EXPECT_NE(low.failure().find("dense end 0.012 came out dilute"), std::string::npos)
      << low.failure();
  EXPECT_EQ(low.runs(), 2);
  const Bisection high = search(0.031, 0, 0.012, 0.030, 0.0005);
  EXPECT_TRUE(high.failed());
  EXPECT_NE(high.failure().find("dilute end"), std::string::npos) << high.failure();
  EXPECT_THROW(Bisection(0.01, 0.01, 1e-3, 1e-5), std::invalid_argument);
  EXPECT_THROW(Bisection(0.01, 0.02, 1e-6, 1e-5), std::invalid_argument);  // grid > tolerance
}

namespace {

Scene stored_run_scene(const std::string& exit_m) {
  return load_scene(std::string(GRANFLOW_SOURCE_DIR) + "/data/scenes/huang2006.ini",
                    {"contact.stiffness_scale=100", "channel.height_m=0.1", "inflow.fixed_n=0",
                     "inflow.speed_m_s=2", "run.duration_s=0.6", "observers.count_interval_s=0.002",
                     "observers.energy_interval_s=0", "observers.contacts_interval_s=0",
                     "output.frame_interval_s=0.02", "channel.exit_width_m=" + exit_m});
}

// The count's growth over the window from its end points alone, an estimate independent of the
// classifier's block fit, and the balance of grains it must match.
void check_stored_run(const std::string& file, const std::string& exit_m, FlowState expected) {
  const std::string path = std::string(GRANFLOW_SOURCE_DIR) + "/tests/data/sweep_runs/" + file;
  const RunAnalysis a = analyse_run(path, stored_run_scene(exit_m), ClassifierRule{});
  EXPECT_EQ(a.state.state, expected) << a.state.reason;
  EXPECT_EQ(a.pile_height_m, -1) << "a file without frames has no pile to measure";
  const cg::ObservablesReader r(path);
  const auto n = r.observable("particle_count");
  auto at = [&](double t) {
    std::size_t k = 0;
    while (k + 1 < n.time_s.size() && n.time_s[k] < t - 1e-9) ++k;
    return n.value[k];
  };
  const double end_points = (at(0.6) - at(0.3)) / 0.3;
  // The end points carry the count's fluctuation (tens of grains) over 0.3 s: within 40 /s plus
  // four of the fit's errors.
  EXPECT_NEAR(a.state.growth.value, end_points, 40 + 4 * a.state.growth.error);
  // Conservation: growth = achieved inflow - outflow (no grain leaves any other way).
  EXPECT_NEAR(a.state.growth.value, a.state.inflow.value - a.state.outflow.value,
              4 * std::hypot(a.state.growth.error,
                             std::hypot(a.state.inflow.error, a.state.outflow.error)) +
                  1);
}

}  // namespace

TEST(Classifier, StoredEngineRunsAreClassifiedAndConserveGrains) {
  check_stored_run("dense_D4mm.h5", "0.004", FlowState::dense);
  check_stored_run("dilute_D40mm.h5", "0.04", FlowState::dilute);
}

TEST(Classifier, AStoredRunThatFilledTheChannelLaterIsNotCalledDiluteAt5s) {
  // The paper's scene (f = 100, rate-driven, v0 = 0) at D = 20.5 mm for 5 s: the count rose by
  // 26.0 +- 2.1 /s in the second half, inside the 60 /s tolerance, and the run was called dilute
  // by the rule of sitting 21. Run for 15 s the same point filled the channel by 11 s and is
  // dense (data/results/huang2006/dc_error/T15_v0). Now it is undecided: a longer run will tell.
  const std::string path =
      std::string(GRANFLOW_SOURCE_DIR) + "/tests/data/sweep_runs/filling_D20.5mm_v0_5s.h5";
  const Scene scene =
      load_scene(std::string(GRANFLOW_SOURCE_DIR) + "/data/scenes/huang2006.ini",
                 {"contact.stiffness_scale=100", "inflow.fixed_n=0", "inflow.speed_m_s=0",
                  "run.duration_s=5", "observers.energy_interval_s=0",
                  "observers.contacts_interval_s=0", "channel.exit_width_m=0.0205"});
  const RunAnalysis a = analyse_run(path, scene, ClassifierRule{});
  EXPECT_EQ(a.state.state, FlowState::undecided) << a.state.reason;
  EXPECT_NE(a.state.reason.find("filling slowly"), std::string::npos) << a.state.reason;
  // The numbers the run's record kept when it ran (the rule changed, not the fit).
  EXPECT_NEAR(a.state.growth.value, 26.04, 0.01);
  EXPECT_NEAR(a.state.growth.error, 2.15, 0.01);
  // Conservation over the window: growth = achieved inflow - outflow.
  EXPECT_NEAR(a.state.growth.value, a.state.inflow.value - a.state.outflow.value,
              4 * std::hypot(a.state.growth.error, a.state.outflow.error) + 1);
}
