// Scene parsing and validation: defaults, overrides, and one clear message (key, value, allowed
// range) for each class of bad input.
#include <gtest/gtest.h>

#include <cmath>

#include "dem/law_registry.hpp"
#include "dem/run_driver.hpp"
#include "dem/scene.hpp"
#include "dem/scene_keys.hpp"

using namespace granflow;

namespace {
std::string error_of(const std::string& ini, const std::vector<std::string>& sets = {}) {
  try {
    Scene s = scene_from_text(ini, sets, "test.ini");
    check_time_step(s);
  } catch (const SceneError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(Scene, DefaultsAreThePapers) {
  const Scene s = scene_from_text("", {});
  EXPECT_EQ(s.dimension, 2);
  EXPECT_DOUBLE_EQ(s.width_m, 0.06);
  EXPECT_DOUBLE_EQ(s.height_m, 0.3);
  EXPECT_DOUBLE_EQ(s.radius_m, 1e-3);
  EXPECT_DOUBLE_EQ(s.k_n, 5e9);
  EXPECT_DOUBLE_EQ(s.kappa_n, 300);
  EXPECT_DOUBLE_EQ(s.kappa_t, 0.3);
  EXPECT_DOUBLE_EQ(s.mu, 0.2);
  EXPECT_DOUBLE_EQ(s.inflow_rate_per_s, 3000);
  EXPECT_EQ(s.fixed_n, 800);
  EXPECT_DOUBLE_EQ(s.duration_s, 15);
  for (const auto& k : scene_keys()) {
    EXPECT_FALSE(k.source.empty()) << k.name;
    EXPECT_FALSE(k.help.empty()) << k.name;
  }
}

TEST(Scene, SetOverridesFile) {
  const Scene s = scene_from_text("[inflow]\nspeed_m_s = 2\n", {"inflow.speed_m_s=4"});
  EXPECT_DOUBLE_EQ(s.inflow_speed_m_s, 4);
  EXPECT_NE(given_ini(s).find("inflow.speed_m_s=4"), std::string::npos);
}

TEST(Scene, StiffnessSofteningKeepsRestitutionParameter) {
  // beta ~ kappa_n k_n^{-3/5} is unchanged by k -> k/f, kappa -> kappa f^{-3/5} (physics.md 7).
  const Scene a = scene_from_text("", {});
  const Scene b = scene_from_text("", {"contact.stiffness_scale=100"});
  EXPECT_NEAR(b.k_n, a.k_n / 100, 1e-6);
  EXPECT_NEAR(b.kappa_n * std::pow(b.k_n, -0.6), a.kappa_n * std::pow(a.k_n, -0.6), 1e-15);
}

TEST(Scene, UnknownKeyIsNamed) {
  const std::string e = error_of("[channel]\nwidht_m = 0.06\n");
  EXPECT_NE(e.find("channel.widht_m"), std::string::npos) << e;
  EXPECT_NE(e.find("test.ini"), std::string::npos) << e;
  EXPECT_NE(error_of("", {"nope.key=1"}).find("nope.key"), std::string::npos);
}

TEST(Scene, OutOfRangeNamesKeyValueAndRange) {
  const std::string e = error_of("[contact]\nmu = -0.1\n");
  EXPECT_NE(e.find("contact.mu"), std::string::npos) << e;
  EXPECT_NE(e.find("-0.1"), std::string::npos) << e;
  EXPECT_NE(e.find("[0, 100]"), std::string::npos) << e;
  EXPECT_NE(error_of("[particles]\nradius_m = abc\n").find("not a number"), std::string::npos);
  EXPECT_NE(error_of("[contact]\nnormal_law = hooke\n").find("kuwabara_kono|hertz|linear"),
            std::string::npos);
}

TEST(Scene, ChannelGeometryChecks) {
  const std::string wide = error_of("[channel]\nexit_width_m = 0.06\n");
  EXPECT_NE(wide.find("channel.exit_width_m"), std::string::npos) << wide;
  EXPECT_NE(wide.find("no bottom plate"), std::string::npos) << wide;
  const std::string narrow = error_of("[channel]\nexit_width_m = 0.0015\n");
  EXPECT_NE(narrow.find("narrower than a grain"), std::string::npos) << narrow;
  EXPECT_NE(error_of("[channel]\nwidth_m = -1\n").find("channel.width_m"), std::string::npos);
  EXPECT_EQ(error_of("[channel]\nexit_width_m = 0\n"), "");  // closed is allowed
}

TEST(Scene, TimeStepAboveLimitIsRefused) {
  Scene s = scene_from_text("", {});
  const TimeStepCheck c = check_time_step(s);
  // Auto dt is t_contact / 50 at sqrt(2 g L) = 2.425 m/s for the paper's scene.
  EXPECT_NEAR(c.impact_speed_m_s, std::sqrt(2 * 9.8 * 0.3), 1e-9);
  EXPECT_NEAR(c.dt_s, c.contact_time_s / 50, 1e-18);
  const std::string e = error_of("[run]\ndt_s = 1e-6\n");
  EXPECT_NE(e.find("run.dt_s"), std::string::npos) << e;
  EXPECT_NE(e.find("stability limit"), std::string::npos) << e;
  EXPECT_EQ(error_of("[run]\ndt_s = 1e-6\n[guard]\nenabled = false\n"), "");
}

// Every scene comes resolved from the parser: the automatic dt is set once, recorded with all its
// digits (the resolved scene given back as a file runs with this very step), and checking it
// changes nothing. A Scene made by hand, never resolved, is refused with the key named.
TEST(Scene, TheTimeStepIsResolvedOnceWhenTheSceneIsRead) {
  const Scene s = scene_from_text("", {"contact.stiffness_scale=30"});
  ASSERT_GT(s.dt_s, 0.0);
  const std::string text = s.values.at("run.dt_s");
  EXPECT_EQ(std::strtod(text.c_str(), nullptr), s.dt_s) << text;
  const Scene again = scene_from_text(resolved_ini(s), {});
  EXPECT_EQ(again.dt_s, s.dt_s);
  EXPECT_EQ(again.values.at("run.dt_s").find("auto"), std::string::npos);  // given, not auto
  EXPECT_EQ(check_time_step(s).dt_s, s.dt_s);
  EXPECT_EQ(again.k_n, s.k_n);  // the resolved stiffness is not softened a second time
  Scene unresolved;
  unresolved.guard_enabled = false;
  try {
    check_time_step(unresolved);
    FAIL() << "an unresolved scene was accepted";
  } catch (const SceneError& e) {
    EXPECT_NE(std::string(e.what()).find("'run.dt_s'"), std::string::npos) << e.what();
  }
}

// The experiment's tube is 3D only; the slot is the 2D form of a channel.
TEST(Scene, ATubeNeedsThreeDimensions) {
  const std::string e = error_of("[channel]\nshape = tube\n");
  EXPECT_NE(e.find("'channel.shape' = tube needs 'scene.dimension' = 3"), std::string::npos) << e;
  EXPECT_EQ(error_of("[scene]\ndimension = 3\n[channel]\nshape = tube\n"), "");
  EXPECT_NE(error_of("[channel]\nshape = cone\n").find("channel.shape"), std::string::npos);
}

// The experiment's scene (data/scenes/experiment3d.ini) against the numbers it cites: beads reach
// the orifice at the free-fall speed of the 100 cm tube, the inflow is the paper's 24.90 g/s, and
// the contact constants are the paper's rescaled to the beads' radius (sqrt(R)), then softened.
TEST(Scene, TheExperimentSceneKeepsThePapersNumbers) {
  const Scene s =
      load_scene(std::string(GRANFLOW_SOURCE_DIR) + "/data/scenes/experiment3d.ini", {});
  EXPECT_EQ(s.channel_shape, "tube");
  EXPECT_NEAR(arrival_speed_m_s(s) / std::sqrt(2 * 9.8 * 1.0), 1.0, 1e-6);
  EXPECT_NEAR(s.inflow_rate_per_s * grain_spec(s).mass(s.radius_m) / 24.90e-3, 1.0, 1e-5);
  const double f = s.stiffness_scale;
  EXPECT_NEAR(s.k_n * f / (5.0e9 * std::sqrt(0.275)), 1.0, 1e-4);
  EXPECT_NEAR(s.kappa_n * std::pow(f, 0.6) / (300 * std::sqrt(0.275)), 1.0, 1e-4);
  EXPECT_NO_THROW(check_time_step(s));
}

// A key set twice by --set is an error, as it is in a file: which value was meant is unknown.
TEST(Scene, KeySetTwiceIsAnError) {
  try {
    scene_from_text("", {"contact.stiffness_scale=100", "contact.stiffness_scale=30"});
    FAIL() << "accepted a key set twice";
  } catch (const SceneError& e) {
    EXPECT_NE(std::string(e.what()).find("'contact.stiffness_scale' given twice"),
              std::string::npos)
        << e.what();
  }
}

// The law registry (dem/law_registry.hpp): one row per law, and everything that names a law
// goes through it.
TEST(LawRegistry, EveryRowMakesItsOwnLawAndNamesRealKeys) {
  const KeySpec* normal_key = find_key("contact.normal_law");
  const KeySpec* tangential_key = find_key("contact.tangential_law");
  ASSERT_TRUE(normal_key && tangential_key);
  EXPECT_EQ(normal_key->choices, normal_law_names());
  EXPECT_EQ(tangential_key->choices, tangential_law_names());
  for (const auto& row : normal_laws()) {
    const Scene s = scene_from_text(
        "", {std::string("contact.normal_law=") + row.name, "contact.tangential_law=none"});
    std::visit([&](const auto& law) { EXPECT_STREQ(law.name, row.name); }, make_normal(s));
    for (const char* k : row.keys) EXPECT_NE(find_key(k), nullptr) << row.name << ": " << k;
  }
  for (const auto& row : tangential_laws()) {
    const Scene s = scene_from_text("", {std::string("contact.tangential_law=") + row.name});
    std::visit(
        [&](const auto& law) {
          EXPECT_STREQ(law.name, row.name);
          EXPECT_EQ(std::decay_t<decltype(law)>::has_history, row.has_history) << row.name;
        },
        make_tangential(s));
    EXPECT_EQ(row.has_history, row.history[0] != '\0') << row.name << " says what it keeps";
    for (const char* k : row.keys) EXPECT_NE(find_key(k), nullptr) << row.name << ": " << k;
  }
}

TEST(LawRegistry, FrictionThatCanDoNoWorkIsNoCodeAndAnUnknownNameIsAnError) {
  EXPECT_TRUE(
      std::holds_alternative<NoTangential>(make_tangential(scene_from_text("", {"contact.mu=0"}))));
  EXPECT_TRUE(std::holds_alternative<NoTangential>(
      make_tangential(scene_from_text("", {"contact.kappa_t=0"}))));
  EXPECT_TRUE(
      std::holds_alternative<ViscousCoulombTangential>(make_tangential(scene_from_text("", {}))));
  Scene s = scene_from_text("", {});
  s.normal_law = "hookean";  // past the parser, which refuses it already
  try {
    (void)make_normal(s);
    ADD_FAILURE() << "an unknown law was made";
  } catch (const SceneError& e) {
    EXPECT_NE(std::string(e.what()).find("allowed: kuwabara_kono, hertz, linear"),
              std::string::npos)
        << e.what();
  }
  s.tangential_law = "coulomb";
  EXPECT_THROW((void)make_tangential(s), SceneError);
}

// Every key of the table goes to a Scene member through its own row (dem/scene_keys.hpp): a
// value set on the command line arrives in the member, and a softened key's member gets f^e.
TEST(Scene, EveryKeyIsBoundToItsMember) {
  for (const auto& k : scene_keys()) {
    EXPECT_TRUE(static_cast<bool>(k.assign)) << k.name << " is read into no member";
    if (k.softening_exponent != 0) {
      EXPECT_NE(k.real_member, nullptr) << k.name;
    }
  }
  const Scene s =
      scene_from_text("", {"channel.width_m=0.07", "run.seed=12345678901", "output.slots=by_id",
                           "output.contacts=true", "inflow.fixed_n=17", "scene.dimension=3",
                           "contact.stiffness_scale=32", "contact.kappa_t=0.5"});
  EXPECT_EQ(s.width_m, 0.07);
  EXPECT_EQ(s.seed, 12345678901u);
  EXPECT_TRUE(s.slots_by_id);
  EXPECT_TRUE(s.output_contacts);
  EXPECT_EQ(s.fixed_n, 17);
  EXPECT_EQ(s.dimension, 3);
  EXPECT_EQ(s.k_n, 5.0e9 / 32);                      // e = -1: a division
  EXPECT_EQ(s.kappa_t, 0.5 * std::pow(32.0, -0.4));  // physics.md 7
  EXPECT_EQ(s.kappa_n, 300 * std::pow(32.0, -0.6));
}
