// Which documented interface (api/SHADERS.md) each name a custom program may declare belongs
// to: the lecture's, the modern set, Angel's textbook names and LearnOpenGL's. A program's
// interfaces are detected from what the linked program declares; the reply reports them. The
// attribute names of each semantic (the defaults and the presets') and the list of every
// uniform name the near-miss hints compare with live here too.
#pragma once

#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <shadepipe/shaders.hpp>

#include "program/custom_interface.hpp"

namespace shadepipe::detail {

enum class Interface { lecture, modern, angel, learnopengl };

/// "lecture", "modern", "angel", "learnopengl".
std::string_view interface_name(Interface interface);

/// The interface a uniform name belongs to, whatever its declared type; nullopt for a name
/// of none. `shared` is set for uView and uProjection, which the lecture and the modern set
/// both have (reported as modern).
std::optional<Interface> uniform_interface(std::string_view name, bool* shared = nullptr);

/// The interfaces of a linked program: those of the uniforms it declares (samplers and
/// other opaque types aside: no interface binds them) and of the preset attribute names it
/// is fed through, each once, in enum order. uView and uProjection count for the lecture
/// when the program declares another lecture name, else for the modern set.
std::vector<Interface> detect_interfaces(const std::vector<DeclaredUniform>& uniforms,
                                         std::span<const Interface> attribute_interfaces);

/// Adds the names of a program's interfaces to those of a render (RenderOutput::interfaces),
/// keeping each once and their enum order, "none" last for a program with none.
void add_interface_names(std::vector<std::string>& names, std::span<const Interface> found);

/// An attribute name shadepipe feeds a semantic through without being told: the default
/// (no preset) or a preset's.
struct AttributeName {
  std::string_view name;
  std::optional<Interface> preset;
};
/// The default name first, then Angel's and LearnOpenGL's (where they differ from it).
std::span<const AttributeName> attribute_names(VertexSemantic semantic);

/// Every uniform name of every interface, with "[]" where an array index goes
/// ("uLights[].position"): what the near-miss hints compare an unbound uniform with.
std::span<const std::string> interface_uniform_names();

/// "uLights[3].position" -> "uLights[].position": the form interface_uniform_names() uses.
std::string without_indices(std::string_view name);
/// "uLights[].position" with the indices of "uLight[3].pos" -> "uLights[3].position"; the
/// missing indices are 0.
std::string with_indices(std::string_view pattern, std::string_view indexed);

}  // namespace shadepipe::detail
