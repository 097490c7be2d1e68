// The accuracy budget without GL: the request field "accuracy" (which fields it leaves
// free), the model's contract (explicit fields kept, the budget met at a predicted cost
// that falls as the budget loosens, warnings for what it cannot model) and the reply's
// stats.accuracy. The budget against real renders is tests/accuracy/.
#include <gtest/gtest.h>

#include <string>
#include <variant>

#include <shadepipe/accuracy.hpp>
#include <shadepipe/json/json_text.hpp>

#include "protocol/reply.hpp"
#include "protocol/request.hpp"

namespace shadepipe::server {
namespace {

Request parse_ok(const std::string& text) {
  auto j = parse_json_text(text);
  EXPECT_TRUE(j.ok());
  auto r = parse_request(j.value());
  if (!r) {
    ADD_FAILURE() << r.error().message << " at " << r.error().path;
    return {};
  }
  return std::move(r).value();
}

Error parse_fail(const std::string& text) {
  auto r = parse_request(parse_json_text(text).value());
  EXPECT_FALSE(r.ok()) << text;
  return r ? Error{} : r.error();
}

TEST(AccuracyRequest, AbsentMeansNothingIsChosen) {
  const Request r = parse_ok("{}");
  EXPECT_FALSE(r.accuracy.has_value());
}

TEST(AccuracyRequest, LeavesOutOnlyWhatTheRequestOmits) {
  const Request r = parse_ok(R"({"accuracy": 0.5, "objects": [
      {"name": "a", "mesh": {"primitive": "sphere", "slices": 20}},
      {"name": "b", "mesh": {"primitive": "sphere", "exact": false, "stacks": 9}},
      {"name": "c", "mesh": {"primitive": "torus"}}]})");
  ASSERT_TRUE(r.accuracy.has_value());
  EXPECT_DOUBLE_EQ(r.accuracy->budget, 0.5);
  EXPECT_TRUE(r.accuracy->msaa);
  ASSERT_EQ(r.accuracy->objects.size(), 3u);
  EXPECT_FALSE(r.accuracy->objects[0].slices);
  EXPECT_TRUE(r.accuracy->objects[0].stacks);
  EXPECT_TRUE(r.accuracy->objects[0].exact);
  EXPECT_TRUE(r.accuracy->objects[1].slices);
  EXPECT_FALSE(r.accuracy->objects[1].stacks);
  EXPECT_FALSE(r.accuracy->objects[1].exact);
  EXPECT_TRUE(r.accuracy->objects[2].slices);
  EXPECT_FALSE(parse_ok(R"({"accuracy": 2, "msaa": 4})").accuracy->msaa);
}

TEST(AccuracyRequest, MustBeAPositiveNumber) {
  for (const char* bad : {R"({"accuracy": 0})", R"({"accuracy": -1})", R"({"accuracy": "1"})",
                          R"({"accuracy": null})"}) {
    const Error e = parse_fail(bad);
    EXPECT_EQ(e.code, ErrorCode::invalid_request) << bad;
    EXPECT_EQ(e.path, "/accuracy") << bad;
  }
}

Scene two_object_scene() {
  Scene s = default_scene();
  s.width = s.height = 128;
  Object torus;
  torus.name = "ring";
  torus.mesh = TorusMesh{};
  torus.model = compose_transform({0.6, 0.0, 0.5}, {1, 0, 0}, 50.0, {0.5, 0.5, 0.5});
  s.objects.push_back(torus);
  return s;
}

TEST(AccuracyModel, ExplicitFieldsAreKept) {
  Scene s = two_object_scene();
  AccuracyRequest request;
  request.budget = 0.05;
  request.msaa = false;
  s.msaa = 1;
  request.objects = {AccuracyFreedom{false, false, false}, AccuracyFreedom{true, false, true}};
  std::get<SphereMesh>(s.objects[0].mesh).slices = 10;
  std::get<SphereMesh>(s.objects[0].mesh).stacks = 5;
  std::get<TorusMesh>(s.objects[1].mesh).stacks = 7;
  auto plan = plan_accuracy(s, request);
  ASSERT_TRUE(plan.ok());
  EXPECT_EQ(plan->msaa, 1);
  EXPECT_FALSE(plan->msaa_chosen);
  EXPECT_EQ(plan->objects[0].slices, 10);
  EXPECT_EQ(plan->objects[0].stacks, 5);
  EXPECT_FALSE(plan->objects[0].exact);
  EXPECT_TRUE(plan->objects[0].chosen.empty());
  EXPECT_EQ(plan->objects[1].stacks, 7);
  EXPECT_EQ(plan->objects[1].chosen, std::vector<std::string>{"slices"});
  // A 10 x 5 sphere cannot meet 0.05 levels: the plan says so.
  EXPECT_FALSE(plan->met);
  ASSERT_FALSE(plan->warnings.empty());
  EXPECT_EQ(plan->warnings[0].rfind("/accuracy: the budget of 0.05 levels cannot be met", 0), 0u)
      << plan->warnings[0];
}

TEST(AccuracyModel, MeetsTheBudgetAndCostsLessWhenItLoosens) {
  const Scene s = two_object_scene();
  double last_ms = 1e300;
  for (const double budget : {0.5, 1.0, 2.0, 4.0}) {
    AccuracyRequest request;
    request.budget = budget;
    auto plan = plan_accuracy(s, request);
    ASSERT_TRUE(plan.ok());
    EXPECT_TRUE(plan->met) << budget;
    EXPECT_LE(plan->predicted_error, budget);
    EXPECT_LE(plan->predicted_ms, last_ms) << budget;
    last_ms = plan->predicted_ms;
    // The applied scene predicts what the plan said.
    Scene applied = s;
    apply_accuracy(applied, plan.value());
    auto again = predict_accuracy(applied);
    ASSERT_TRUE(again.ok());
    EXPECT_NEAR(again->predicted_error, plan->predicted_error, 1e-9);
  }
}

// The plan is the cheapest of its neighbours: no one object's other option (another
// tessellation, or exact for a sphere) is predicted within the budget for less. The walk
// down each object's hull alone overshoots (without the back-off after it, the torus here
// keeps a finer tessellation at a budget of 2.13 where 24 slices would do).
TEST(AccuracyModel, NoOtherOptionOfOneObjectMeetsTheBudgetForLess) {
  Scene one = default_scene();
  one.width = one.height = 128;
  one.shading = Shading::gouraud;
  int compared = 0;
  for (const Scene& s : {one, two_object_scene()})
    for (double budget = 0.02; budget < 8.0; budget *= 1.1) {
      AccuracyRequest request;
      request.budget = budget;
      const AccuracyPlan plan = plan_accuracy(s, request).value();
      if (!plan.met) continue;
      Scene applied = s;
      apply_accuracy(applied, plan);
      for (std::size_t i = 0; i < applied.objects.size(); ++i)
        for (const int slices : {8, 12, 16, 24, 32, 48, 64, 96, 128, 192, 256, 384, 512})
          for (const bool exact : {false, true}) {
            Scene other = applied;
            if (auto* sp = std::get_if<SphereMesh>(&other.objects[i].mesh)) {
              *sp = SphereMesh{sp->radius, slices, slices / 2, exact};
            } else if (auto* t = std::get_if<TorusMesh>(&other.objects[i].mesh)) {
              if (exact) continue;
              t->slices = slices;
              t->stacks = slices / 2;
            }
            const AccuracyPlan p = predict_accuracy(other).value();
            if (p.predicted_error > budget) continue;
            ++compared;
            EXPECT_GE(p.predicted_ms, plan.predicted_ms - 1e-12)
                << "budget " << budget << ", object " << i << ": " << slices << " slices"
                << (exact ? ", exact" : "");
          }
    }
  EXPECT_GT(compared, 0);
}

TEST(AccuracyModel, FinerTessellationPredictsLessError) {
  Scene s = default_scene();
  s.width = s.height = 256;
  double last = 1e300;
  for (const int slices : {8, 16, 32, 64, 128}) {
    std::get<SphereMesh>(s.objects[0].mesh) = SphereMesh{1.0, slices, slices / 2, false};
    const double e = predict_accuracy(s).value().predicted_error;
    EXPECT_LT(e, last) << slices;
    last = e;
  }
}

TEST(AccuracyModel, FacetNormalsCountWhereTheColourTurnsWithTheNormal) {
  Scene s = default_scene();
  s.width = s.height = 256;
  const auto facets = [&](int slices) {
    std::get<SphereMesh>(s.objects[0].mesh) = SphereMesh{1.0, slices, slices / 2, false};
    return predict_accuracy(s).value().objects[0].terms.facets;
  };
  // The facets' depth below the sphere, and with it each normal's tilt, goes with the facet
  // angle squared: a quarter of it for twice the slices, once the tilts are small.
  const double b64 = facets(64), b128 = facets(128);
  ASSERT_GT(b128, 0.0);
  EXPECT_GT(b64 / b128, 3.5);
  EXPECT_LT(b64 / b128, 4.5);
  EXPECT_GT(facets(8), b64);
  // Unlit, the colour does not turn with the normal: nothing to get wrong across the disc.
  s.lights.clear();
  EXPECT_EQ(facets(8), 0.0);
}

TEST(AccuracyModel, AnUnreachableBudgetTakesTheCheapestPlanNearTheLeastError) {
  Scene s = default_scene();
  s.width = s.height = 128;
  AccuracyRequest request;
  request.budget = 1e-4;
  auto plan = plan_accuracy(s, request);
  ASSERT_TRUE(plan.ok());
  EXPECT_FALSE(plan->met);
  ASSERT_FALSE(plan->warnings.empty());
  EXPECT_EQ(plan->warnings[0].rfind("/accuracy: the budget of 0.0001 levels cannot be met", 0), 0u)
      << plan->warnings[0];
  // The least predicted error the model can reach here: an exact sphere at msaa 4 (finer
  // than any mesh). The plan is within 10 % of it, and no dearer than it.
  Scene least = s;
  least.msaa = 4;
  std::get<SphereMesh>(least.objects[0].mesh).exact = true;
  const AccuracyPlan floor = predict_accuracy(least).value();
  EXPECT_LE(plan->predicted_error, 1.1 * floor.predicted_error);
  EXPECT_LE(plan->predicted_ms, floor.predicted_ms);
}

TEST(AccuracyModel, AnObjectHiddenBehindASphereAddsNoError) {
  Scene s = default_scene();
  s.width = s.height = 128;
  const double alone = predict_accuracy(s).value().predicted_error;
  // Nearer and larger on screen, but not so near that its outline leaves the frame: the
  // model counts only the silhouette inside it.
  Object front = s.objects[0];
  front.name = "front";
  front.model = compose_transform({0.0, 0.0, 0.5}, {0, 1, 0}, 0.0, {0.9, 0.9, 0.9});
  s.objects.push_back(front);
  const AccuracyPlan both = predict_accuracy(s).value();
  EXPECT_EQ(both.objects[0].predicted_error, 0.0);
  EXPECT_GT(both.objects[1].predicted_error, alone);
}

TEST(AccuracyModel, ASilhouetteBeforeAnObjectOfItsColourShowsLittle) {
  // Unlit, every point of both spheres shows the same colour: in front of the other sphere
  // a silhouette has nothing to alias against, against the background it has.
  Scene s = default_scene();
  s.width = s.height = 128;
  s.lights.clear();
  s.global_ambient = glm::dvec3(1.0);
  s.objects[0].model = compose_transform({0.0, 0.0, 0.5}, {0, 1, 0}, 0.0, {0.3, 0.3, 0.3});
  const double alone = predict_accuracy(s).value().objects[0].terms.edge;
  ASSERT_GT(alone, 0.0);
  Object back = s.objects[0];
  back.name = "back";
  back.model = compose_transform({0.0, 0.0, -2.0}, {0, 1, 0}, 0.0, {2.0, 2.0, 2.0});
  s.objects.push_back(back);
  EXPECT_LT(predict_accuracy(s).value().objects[0].terms.edge, 0.01 * alone);
}

TEST(AccuracyModel, StepsInsideTheOutlineCountAtEveryTessellation) {
  Scene s = default_scene();
  s.width = s.height = 128;
  auto& sphere = std::get<SphereMesh>(s.objects[0].mesh);
  sphere.slices = 512;
  sphere.stacks = 256;
  const auto terms = [&] { return predict_accuracy(s).value().objects[0].terms; };
  // A spot cone whose edge crosses the sphere: the step is aliased per fragment, and
  // smeared over the facets besides under Gouraud.
  s.lights[0].position = glm::dvec4(0.0, 0.0, 4.0, 1.0);
  s.lights[0].spot = Spot{{0.0, 0.0, -1.0}, 10.0, 0.0};
  const AccuracyTerms phong = terms();
  EXPECT_GT(phong.spot, 0.0);
  EXPECT_EQ(phong.spot_smear, 0.0);
  s.shading = Shading::gouraud;
  EXPECT_NEAR(terms().spot, phong.spot, 1e-12);
  EXPECT_GT(terms().spot_smear, 0.0);
  // A cone that holds the whole sphere has no edge on it.
  s.lights[0].spot->cutoff_deg = 60.0;
  EXPECT_EQ(terms().spot, 0.0);
  // Shininess 0: the specular term is whole up to where N.L crosses 0, and stops there. The
  // step is aliased under Phong too; without specular there is none.
  s.shading = Shading::phong;
  s.lights[0].spot.reset();
  s.lights[0].position = glm::dvec4(3.0, 0.0, 0.0, 1.0);
  s.materials["default"].shininess = 0.0;
  EXPECT_GT(terms().terminator, 0.0);
  EXPECT_EQ(terms().terminator_smear, 0.0);
  s.materials["default"].specular = glm::dvec3(0.0);
  EXPECT_EQ(terms().terminator, 0.0);
}

TEST(AccuracyModel, InlineMeshesAreLeftOutWithAWarning) {
  Scene s = default_scene();
  Object tri;
  tri.name = "tri";
  tri.mesh = InlineMesh{{0, 0, 0, 1, 0, 0, 0, 1, 0}, {}, {}};
  s.objects.push_back(tri);
  auto plan = plan_accuracy(s, AccuracyRequest{});
  ASSERT_TRUE(plan.ok());
  EXPECT_FALSE(plan->objects[1].modelled);
  ASSERT_FALSE(plan->warnings.empty());
  EXPECT_EQ(plan->warnings.back(),
            "/objects/1: the accuracy model leaves this object out of its prediction (its mesh "
            "is not a built-in primitive)");
}

TEST(AccuracyModel, ReferenceShadesPerFragmentWithFineTori) {
  Scene s = two_object_scene();
  s.shading = Shading::gouraud;
  s.objects[0].shading = Shading::flat;
  const Scene ref = accuracy_reference(s);
  EXPECT_EQ(ref.shading, Shading::phong);
  EXPECT_FALSE(ref.objects[0].shading.has_value());
  EXPECT_EQ(std::get<TorusMesh>(ref.objects[1].mesh).slices, kReferenceTorusSlices);
}

TEST(AccuracyReply, StatsSayWhatWasChosen) {
  AccuracyPlan plan;
  plan.budget = 0.5;
  plan.msaa = 4;
  plan.msaa_chosen = true;
  plan.predicted_error = 0.123456;
  plan.predicted_ms = 1.23456;
  AccuracyObjectChoice c;
  c.object = 0;
  c.name = "ball";
  c.primitive = "sphere";
  c.slices = 96;
  c.stacks = 48;
  c.chosen = {"slices", "stacks", "exact"};
  c.predicted_error = 0.123456;
  plan.objects.push_back(c);
  EXPECT_EQ(accuracy_json(plan).dump(),
            R"({"budget":0.5,"predicted_error":0.1235,"met":true,"msaa":4,"msaa_chosen":true,)"
            R"("predicted_ms":1.235,"objects":[{"index":0,"name":"ball","primitive":"sphere",)"
            R"("slices":96,"stacks":48,"exact":false,"chosen":["slices","stacks","exact"],)"
            R"("modelled":true,"predicted_error":0.1235}]})");
}

}  // namespace
}  // namespace shadepipe::server
