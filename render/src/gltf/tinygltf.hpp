// The one way shadepipe includes Debian's tinygltf 2.7.0 (/usr/include/tiny_gltf.h).
//
// The same macros must hold wherever the header is read, and exactly one file
// (tinygltf_impl.cpp) compiles its implementation. Image decoding and writing are compiled
// out (scenes draw no textures, and stb_image is where the hostile-PNG bugs live), external
// images are never opened, and tinygltf's own filesystem callbacks are compiled out so that
// every file access goes through the callbacks gltf_document.cpp installs. The symbols are
// hidden, so the library exports no tinygltf:: names that could clash with another copy.
#pragma once

#define TINYGLTF_NO_STB_IMAGE
#define TINYGLTF_NO_STB_IMAGE_WRITE
#define TINYGLTF_NO_EXTERNAL_IMAGE
#define TINYGLTF_NO_FS

// Every header tiny_gltf.h includes comes first, outside the hidden region: a libc function
// first declared under push(hidden) (__assert_fail, when NDEBUG is not set) would be bound
// as a hidden symbol, which no shared library can resolve, and the link fails.
#include <array>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <limits>
#include <map>
#include <string>
#include <vector>
#ifdef TINYGLTF_IMPLEMENTATION
#include <algorithm>
#include <cstdio>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>
#endif

#pragma GCC visibility push(hidden)
#include <tiny_gltf.h>
#pragma GCC visibility pop
