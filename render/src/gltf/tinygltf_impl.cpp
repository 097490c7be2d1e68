// tinygltf's implementation, compiled once with the macros of tinygltf.hpp. Its writer
// (unused) still names std::ofstream, which TINYGLTF_NO_FS leaves undeclared.
#include <fstream>

#define TINYGLTF_IMPLEMENTATION
#include "gltf/tinygltf.hpp"
