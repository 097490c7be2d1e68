// The accuracy budget (api/REQUEST.md, "Accuracy"): a request names the error it accepts
// and the service chooses, per built-in primitive, the tessellation, the sample count and
// the exact-sphere mode it left out, at the least predicted cost.
//
// The error is the mean absolute difference, in 8-bit levels over every pixel and the three
// colour channels, between the GL image and the accuracy reference: the float64 reference
// renderer at 4 x 4 supersampling with per-fragment shading, exact spheres, cubes and planes
// and tori tessellated at kReferenceTorusSlices (accuracy_reference). The choice comes from
// a closed-form model (accuracy_model.cpp), not from trial renders: silhouette chord error
// and edge aliasing from each object's projected size, interpolation error at the
// highlights and spotlight edges for the shading in use, and a linear cost model per
// triangle, fragment and sample. Its constants are fitted to the validation study
// (bench/fit_accuracy.py) at the 0.99 quantile of the study's grid cells weighted by
// 1 / measured error, so that the prediction stays above the measured error in about 98 % of
// the cells; bench/accuracy_study.cpp measures how often its choices miss their budgets
// (about 1 % of the cases).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <shadepipe/error.hpp>
#include <shadepipe/scene.hpp>

namespace shadepipe {

/// The torus tessellation (slices; stacks = slices / 2) the accuracy reference draws.
inline constexpr int kReferenceTorusSlices = 1024;

/// What of one object the model may choose: the fields its request left out.
struct AccuracyFreedom {
  bool slices = true;  ///< sphere and torus slices (plane: subdivisions)
  bool stacks = true;  ///< sphere and torus stacks
  bool exact = true;   ///< spheres: ray-cast or tessellated
};

/// What the model may choose for a scene: one freedom per scene object (missing entries
/// are free), whether msaa is free, and the most samples the context and the server allow.
struct AccuracyRequest {
  double budget = 1.0;  ///< mean absolute error in 8-bit levels, > 0
  std::vector<AccuracyFreedom> objects;
  bool msaa = true;
  int max_samples = 4;
};

/// One object's predicted error split by the model's terms, each in levels over the whole
/// image (api/REQUEST.md, "Accuracy"): what bench/fit_accuracy.py fits the model's
/// constants to, against the study's measurements.
struct AccuracyTerms {
  double edge = 0;        ///< silhouette aliasing of a mesh, cube or plane
  double edge_exact = 0;  ///< silhouette aliasing of an exact sphere
  /// A curved silhouette's pixels shaded once, at their centres (a mesh's at any sample
  /// count, an exact sphere's at one): the colour turns across them with the outline.
  double edge_bend = 0;
  double chord = 0;       ///< a tessellated silhouette inside the true one
  double facets = 0;      ///< the facets' interpolated normals across the disc
  double highlight = 0;   ///< Gouraud at the highlights
  double lambert = 0;     ///< Gouraud over the Lambert term
  double flat = 0;        ///< flat shading
  double planar = 0;      ///< per-vertex lighting over a cube's or plane's faces
  double spot = 0;        ///< spotlight cone edges crossing the object, aliased
  double spot_smear = 0;  ///< the same edges smeared over a facet under Gouraud
  /// The specular term's cut-off where the surface turns from a light, aliased.
  double terminator = 0;
  double terminator_smear = 0;  ///< the same cut-off smeared over a facet under Gouraud
  double sampling = 0;          ///< a highlight sampled per pixel instead of 16 times

  /// The object's predicted error: the sum of the terms (in accuracy_terms()'s order).
  [[nodiscard]] double total() const;
  AccuracyTerms& operator+=(const AccuracyTerms& other);
};

/// One term of AccuracyTerms: its name (the study's CSV column, bench/fit_accuracy.py's
/// TERMS) and the member that holds it.
struct AccuracyTermField {
  const char* name;
  double AccuracyTerms::*value;
};

/// Every term of AccuracyTerms, once: what total(), += and the study's CSV go through.
inline constexpr std::array<AccuracyTermField, 14> accuracy_terms() {
  return {{{"edge", &AccuracyTerms::edge},
           {"edge_exact", &AccuracyTerms::edge_exact},
           {"edge_bend", &AccuracyTerms::edge_bend},
           {"chord", &AccuracyTerms::chord},
           {"facets", &AccuracyTerms::facets},
           {"highlight", &AccuracyTerms::highlight},
           {"lambert", &AccuracyTerms::lambert},
           {"flat", &AccuracyTerms::flat},
           {"planar", &AccuracyTerms::planar},
           {"spot", &AccuracyTerms::spot},
           {"spot_smear", &AccuracyTerms::spot_smear},
           {"terminator", &AccuracyTerms::terminator},
           {"terminator_smear", &AccuracyTerms::terminator_smear},
           {"sampling", &AccuracyTerms::sampling}}};
}

inline double AccuracyTerms::total() const {
  double sum = 0;
  for (const AccuracyTermField& f : accuracy_terms()) sum += this->*f.value;
  return sum;
}

inline AccuracyTerms& AccuracyTerms::operator+=(const AccuracyTerms& other) {
  for (const AccuracyTermField& f : accuracy_terms()) this->*f.value += other.*f.value;
  return *this;
}

/// The model's choice for one object (its configuration after the plan is applied).
struct AccuracyObjectChoice {
  std::size_t object = 0;      ///< index in Scene::objects
  std::string name;            ///< Object::name
  std::string primitive;       ///< sphere, torus, cube, plane, or "mesh" (inline: not modelled)
  int slices = 0, stacks = 0;  ///< sphere/torus; plane: slices = subdivisions
  bool exact = false;
  bool modelled = true;             ///< false: left out of the prediction (see warnings)
  std::vector<std::string> chosen;  ///< the fields the model set ("slices", "stacks", "exact")
  double predicted_error = 0;       ///< this object's share of the image's error, in levels
  AccuracyTerms terms;              ///< predicted_error by term
  double predicted_ms = 0;          ///< this object's share of the predicted render time
};

/// The model's choice for a scene.
struct AccuracyPlan {
  double budget = 0;
  int msaa = 1;
  bool msaa_chosen = false;    ///< the model set msaa (the request left it out)
  double predicted_error = 0;  ///< the whole image, in levels (sum over objects)
  double predicted_ms = 0;     ///< render time on the study's context (llvmpipe), ms
  bool met = true;             ///< predicted_error <= budget
  std::vector<AccuracyObjectChoice> objects;
  /// What the model cannot account for (objects with custom shaders, inline meshes,
  /// polygon modes other than fill, a budget it cannot meet): for the reply's warnings.
  std::vector<std::string> warnings;
};

/// The error the model predicts for the scene as it stands (every field as set), per
/// object and in total, with `msaa` = scene.msaa; no choice is made. Fails as
/// prepare_frame does on an invalid scene.
Result<AccuracyPlan> predict_accuracy(const Scene& scene);

/// Chooses the free fields of `request` for the scene at the least predicted cost whose
/// predicted error is within the budget (or, when none is, the cheapest predicted within
/// 10 % of the least error it can reach, with a warning). The scene is not changed;
/// apply_accuracy does that.
Result<AccuracyPlan> plan_accuracy(const Scene& scene, const AccuracyRequest& request);

/// Sets the scene's msaa and its objects' tessellation and exact flags as the plan says.
void apply_accuracy(Scene& scene, const AccuracyPlan& plan);

/// The scene the accuracy budget is measured against, to give to render_reference with
/// ReferenceOptions::supersample = 4: every object shaded per fragment, tori at
/// kReferenceTorusSlices (spheres, cubes and planes are ray-cast under per-fragment shading).
Scene accuracy_reference(const Scene& scene);

}  // namespace shadepipe
