# Debian packages through CPack (`cmake --build build --target package`, README.md#install):
#   shadepipe          the executable, its shared library, the systemd units, the man page
#   libshadepipe-dev   the headers, the unversioned .so link and the CMake package
# Dependencies come from dpkg-shlibdeps. The files Debian policy wants in every package (a
# copyright file, a changelog, a compressed man page) are made here from packaging/debian/;
# tests/package/deb.sh checks the result with lintian and runs it from an unpacked root.

set(shadepipe_doc_dir ${CMAKE_INSTALL_DATAROOTDIR}/doc)
set(shadepipe_pkg_files ${CMAKE_CURRENT_BINARY_DIR}/packaging)
find_program(SHADEPIPE_GZIP gzip REQUIRED)

# Debian wants changelogs and man pages compressed with gzip -9n (no name, no time stamp),
# so that the bytes do not depend on when they were built.
function(shadepipe_gzip source output)
  add_custom_command(OUTPUT ${output}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${shadepipe_pkg_files}
    COMMAND ${SHADEPIPE_GZIP} -9n -c ${source} > ${output}
    DEPENDS ${source} VERBATIM)
endfunction()
shadepipe_gzip(${PROJECT_SOURCE_DIR}/packaging/debian/changelog
               ${shadepipe_pkg_files}/changelog.Debian.gz)
shadepipe_gzip(${PROJECT_SOURCE_DIR}/docs/shadepipe.1 ${shadepipe_pkg_files}/shadepipe.1.gz)
add_custom_target(shadepipe_package_files ALL
  DEPENDS ${shadepipe_pkg_files}/changelog.Debian.gz ${shadepipe_pkg_files}/shadepipe.1.gz)

install(FILES ${shadepipe_pkg_files}/shadepipe.1.gz
        DESTINATION ${CMAKE_INSTALL_MANDIR}/man1 COMPONENT shadepipe)
foreach(package shadepipe libshadepipe-dev)
  if(package STREQUAL "shadepipe")
    set(component shadepipe)
  else()
    set(component dev)
  endif()
  install(FILES ${PROJECT_SOURCE_DIR}/packaging/debian/copyright
                ${shadepipe_pkg_files}/changelog.Debian.gz
          DESTINATION ${shadepipe_doc_dir}/${package} COMPONENT ${component})
endforeach()

# The units, under the prefix: /usr/lib/systemd/system in the package (systemd reads it;
# on Debian 12 /lib is /usr/lib).
file(GLOB shadepipe_units CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/packaging/systemd/*.service
                                            ${PROJECT_SOURCE_DIR}/packaging/systemd/*.socket)
install(FILES ${shadepipe_units} DESTINATION lib/systemd/system COMPONENT shadepipe)

# An install into /usr (the packages' prefix) needs no RPATH: the loader finds the library
# there, and Debian forbids a custom search path. Other prefixes keep $ORIGIN/../lib.
install(CODE [[
  if(CMAKE_INSTALL_PREFIX STREQUAL "/usr")
    file(RPATH_REMOVE FILE "$ENV{DESTDIR}${CMAKE_INSTALL_PREFIX}/bin/shadepipe")
  endif()
]] COMPONENT shadepipe)

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME shadepipe)
set(CPACK_PACKAGE_VENDOR "the shadepipe authors")
set(CPACK_PACKAGE_CONTACT "shadepipe maintainers <maintainers@shadepipe.example.org>")
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_STRIP_FILES ON)
set(CPACK_DEB_COMPONENT_INSTALL ON)
set(CPACK_COMPONENTS_ALL shadepipe dev)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_RELEASE 1)
set(CPACK_DEBIAN_PACKAGE_SECTION graphics)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_GENERATE_SHLIBS ON)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
set(CPACK_DEBIAN_PACKAGE_HOMEPAGE "https://shadepipe.example.org/")

set(CPACK_DEBIAN_SHADEPIPE_PACKAGE_NAME shadepipe)
set(CPACK_DEBIAN_SHADEPIPE_PACKAGE_SECTION graphics)
# Beyond what dpkg-shlibdeps finds: the Mesa drivers behind EGL (llvmpipe needs the DRI
# driver package) and the libOSMesa that the osmesa backend opens at run time.
set(CPACK_DEBIAN_SHADEPIPE_PACKAGE_DEPENDS "libgl1-mesa-dri")
set(CPACK_DEBIAN_SHADEPIPE_PACKAGE_RECOMMENDS "libosmesa6")
# The library's ldconfig run as a dpkg trigger (Debian's way) rather than CPack's postinst
# and postrm calls, which the two scripts of packaging/debian/ replace.
set(CPACK_DEBIAN_SHADEPIPE_PACKAGE_CONTROL_EXTRA
  ${PROJECT_SOURCE_DIR}/packaging/debian/triggers ${PROJECT_SOURCE_DIR}/packaging/debian/postinst
  ${PROJECT_SOURCE_DIR}/packaging/debian/postrm)
set(CPACK_COMPONENT_SHADEPIPE_DESCRIPTION
  "headless OpenGL rendering service for scripts and shader autograders
shadepipe renders scene and lighting requests (JSON over stdin/stdout, a Unix
socket or TCP) with GLSL Gouraud and Phong shading under the modified Phong
reflection model on a headless OpenGL context (an EGL device, Mesa's
surfaceless platform or OSMesa) and answers with PNG images. It grades
students' shaders against a reference, with timeouts and a worker per
request, and writes Gradescope, PrairieLearn, JUnit and HTML reports.")

set(CPACK_DEBIAN_DEV_PACKAGE_NAME libshadepipe-dev)
set(CPACK_DEBIAN_DEV_PACKAGE_SECTION libdevel)
set(CPACK_DEBIAN_DEV_PACKAGE_DEPENDS "shadepipe (= ${PROJECT_VERSION}-1), libglm-dev")
set(CPACK_COMPONENT_DEV_DESCRIPTION
  "headless OpenGL rendering library of shadepipe (development files)
The C++20 library behind shadepipe: scenes, the modified Phong reflection
model in GLSL, a float64 reference renderer, image comparison and PNG
encoding on a headless OpenGL context. This package holds the headers and the
CMake package (find_package(shadepipe), target shadepipe::render).")

include(CPack)
