// The float64 reference renderer: the same scene, the same lighting rules (docs/MODEL.md),
// computed in double precision on the CPU with no GL at all. It is the truth the GL renderer
// and the speed/accuracy trade-off study are compared against. Analytic primitives under
// per-fragment ("phong") shading are ray-cast exactly; everything else is rasterised from
// the same tessellated meshes the GL renderer draws. api/NUMERICS.md describes the model and
// what it leaves out.
#pragma once

#include <shadepipe/error.hpp>
#include <shadepipe/image.hpp>
#include <shadepipe/scene.hpp>

namespace shadepipe {

struct ReferenceOptions {
  /// N x N samples per pixel, at the centres of an N x N grid over the pixel (the MSAA
  /// analogue); 0 derives N from Scene::msaa: 1 -> 1, 2 or 4 -> 2, 8 or 16 -> 4. At most 16.
  int supersample = 0;
  /// Worker threads; 0 uses std::thread::hardware_concurrency().
  int threads = 0;
  /// false: each sample keeps its colour as computed (times the exposure), above 1 or not,
  /// for float output (EXR) that measures against the unclamped truth.
  bool clamp = true;
};

/// Renders the scene into linear RGBA doubles, top row first (like Image): each sample's
/// colour is clamped to [0, 1] (unless ReferenceOptions::clamp is false), then the N x N samples of
/// a pixel are averaged. Where nothing is hit the background shows (clamped to [0, 1], alpha
/// included).
///
/// Fails with invalid_request on an invalid scene (see validate, path into the scene), on a
/// mesh build_mesh rejects ("/objects/I/mesh..."), on a polygon mode other than fill (the
/// reference models filled polygons only: "/polygon_mode" or "/objects/I/polygon_mode"),
/// and on a supersample option outside [0, 16].
Result<FloatImage> render_reference(const Scene& scene, const ReferenceOptions& options = {});

}  // namespace shadepipe
