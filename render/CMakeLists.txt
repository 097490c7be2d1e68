# shadepipe::render — the core library. EGL, OSMesa, libdeflate and libpng are PRIVATE: the
# public headers speak in scene types only, so nothing that links the library sees GL.

file(GLOB SHADEPIPE_SHADER_FILES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/shaders/*.glsl)
set(embedded ${CMAKE_CURRENT_BINARY_DIR}/embedded_shaders.cpp)
string(REPLACE ";" "|" shader_list "${SHADEPIPE_SHADER_FILES}")
add_custom_command(OUTPUT ${embedded}
  COMMAND ${CMAKE_COMMAND} -DOUT=${embedded} "-DSOURCES=${shader_list}"
          -P ${PROJECT_SOURCE_DIR}/cmake/EmbedShaders.cmake
  DEPENDS ${SHADEPIPE_SHADER_FILES} ${PROJECT_SOURCE_DIR}/cmake/EmbedShaders.cmake
  COMMENT "Embedding shaders/*.glsl" VERBATIM)

# src/ in rooms: context/ (EGL and OSMesa backends), gl/ (the GL entry points and handles),
# renderer/ (the GL frame and draws, the render target, the mesh and texture caches, GL
# error messages), program/ (shader variants, the built-in and custom programs and their
# samplers, the one program builder, the program binary cache), scene/ (scene model, meshes, the frame prepared for both renderers), gltf/ (the
# guarded glTF import), reference/ (the float64 reference renderer and its lighting),
# image/ (PNG and compare).
file(GLOB_RECURSE render_sources CONFIGURE_DEPENDS src/*.cpp)
list(FILTER render_sources EXCLUDE REGEX "osmesa_context\\.cpp$")
list(FILTER render_sources EXCLUDE REGEX "/src/oiio/")
list(FILTER render_sources EXCLUDE REGEX "fast_deflate_avx2\\.cpp$")

# One object library: compiled once, linked into the installed library and into the tests
# (which may also reach internal headers under src/). The glTF checks read JSON with
# shadepipe_json (json/), linked in privately: its symbols are hidden, so the installed
# library neither exports it nor needs it at link time.
add_library(shadepipe_render_obj OBJECT ${render_sources} ${embedded})
target_include_directories(shadepipe_render_obj
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
# zlib and a thread: the PNG encoder's parallel mode (src/image/png.cpp).
find_package(ZLIB REQUIRED)
find_package(Threads REQUIRED)
target_link_libraries(shadepipe_render_obj
  PUBLIC glm::glm
  PRIVATE shadepipe_warnings shadepipe_sanitizers PkgConfig::EGL PkgConfig::DEFLATE PNG::PNG
          ZLIB::ZLIB Threads::Threads nlohmann_json::nlohmann_json shadepipe_json
          ${CMAKE_DL_LIBS})

# glTF: Debian's header-only tinygltf (libtinygltf-dev), compiled once in
# src/gltf/tinygltf_impl.cpp with image decoding and its own file access compiled out
# (src/gltf/tinygltf.hpp); libtinygltf.so is not linked.
find_path(TINYGLTF_INCLUDE_DIR tiny_gltf.h)
if(NOT TINYGLTF_INCLUDE_DIR)
  message(FATAL_ERROR "tiny_gltf.h not found: install libtinygltf-dev (tinygltf 2.7)")
endif()
target_include_directories(shadepipe_render_obj SYSTEM PRIVATE ${TINYGLTF_INCLUDE_DIR})
# The fast PNG level's compressor for AVX2 (src/image/fast_deflate_impl.hpp): one file compiled
# with AVX2, BMI1, BMI2 and POPCNT, used only where the CPU has them (checked at run time);
# x86-64 only.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$" AND
   CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_sources(shadepipe_render_obj PRIVATE src/image/fast_deflate_avx2.cpp)
  set_source_files_properties(src/image/fast_deflate_avx2.cpp PROPERTIES COMPILE_OPTIONS
                              "-mavx2;-mbmi;-mbmi2;-mpopcnt")
  target_compile_definitions(shadepipe_render_obj PRIVATE SHADEPIPE_HAVE_AVX2_KERNELS=1)
endif()
if(OSMESA_FOUND)
  target_sources(shadepipe_render_obj PRIVATE src/context/osmesa_context.cpp)
  target_compile_definitions(shadepipe_render_obj PRIVATE SHADEPIPE_HAVE_OSMESA=1)
  # Headers only: libOSMesa is dlopen()ed when an osmesa context is first asked for
  # (src/context/osmesa_context.cpp), so that processes that never use it (the service's
  # supervisor, EGL workers) do not map it and the LLVM it pulls in.
  target_include_directories(shadepipe_render_obj SYSTEM PRIVATE ${OSMESA_INCLUDE_DIRS})
  message(STATUS "shadepipe: OSMesa backend enabled")
else()
  message(STATUS "shadepipe: libOSMesa not found, the osmesa backend is left out")
endif()

# The OpenImageIO codec (src/oiio/): a module of its own, dlopen()ed by src/image/image_codec.cpp
# the first time a request needs EXR, TIFF or JPEG, so that the supervisor and PNG-only
# workers never map OpenImageIO and the ~260 libraries it pulls in. It sits in a folder
# shadepipe/ beside libshadepipe_render.so, in the build tree and in the install libdir (a
# private folder: a module has no soname to be a library of libdir itself), where the loader
# looks.
if(OpenImageIO_FOUND)
  add_library(shadepipe_oiio MODULE src/oiio/oiio_codec.cpp)
  target_include_directories(shadepipe_oiio PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src
                                                    ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(shadepipe_oiio PRIVATE shadepipe_warnings shadepipe_sanitizers
                                               PkgConfig::OpenImageIO)
  set_target_properties(shadepipe_oiio PROPERTIES PREFIX "lib" OUTPUT_NAME shadepipe_oiio
                        LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/shadepipe)
  target_compile_definitions(shadepipe_render_obj PRIVATE SHADEPIPE_HAVE_OIIO=1
    SHADEPIPE_OIIO_BUILD_DIR="${CMAKE_CURRENT_BINARY_DIR}/shadepipe"
    SHADEPIPE_OIIO_INSTALL_DIR="${CMAKE_INSTALL_FULL_LIBDIR}/shadepipe")
  add_dependencies(shadepipe_render_obj shadepipe_oiio)
  install(TARGETS shadepipe_oiio LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/shadepipe
          COMPONENT shadepipe)
  message(STATUS "shadepipe: OpenImageIO ${OpenImageIO_VERSION} codec module enabled")
else()
  message(STATUS "shadepipe: OpenImageIO left out (SHADEPIPE_WITH_OIIO=${SHADEPIPE_WITH_OIIO}): "
                 "EXR, TIFF and JPEG answer unsupported_format")
endif()

add_library(shadepipe_render SHARED)
add_library(shadepipe::render ALIAS shadepipe_render)
target_link_libraries(shadepipe_render
  PUBLIC glm::glm
  PRIVATE shadepipe_render_obj shadepipe_sanitizers)
target_include_directories(shadepipe_render PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
set_target_properties(shadepipe_render PROPERTIES
  OUTPUT_NAME shadepipe_render VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}
  EXPORT_NAME render)

# The versioned library runs the executable (package shadepipe); the .so link, the headers
# and the CMake package are for building against it (libshadepipe-dev).
install(TARGETS shadepipe_render EXPORT shadepipeTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT shadepipe NAMELINK_COMPONENT dev
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT dev)
install(DIRECTORY include/shadepipe DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} COMPONENT dev)
