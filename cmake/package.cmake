# The installed package (issue 14): `cmake --install BUILD --prefix P` puts
#   P/include/shearcast/*.h                the public API
#   P/lib/libshearcast.so.0.1.0 (SONAME libshearcast.so.0), libshearcast.so
#   P/lib/libshearcast.a                   the same objects, for a static link
#   P/lib/pkgconfig/shearcast.pc           pkg-config
#   P/lib/cmake/shearcast/                 find_package(shearcast): shearcast::shearcast,
#                                          shearcast::shearcast_static
#   P/bin/shearcast                        the command
#   P/share/shearcast/web/                 the browser client (serve finds it)
#   P/share/man/man1/shearcast.1           generated from the option tables
# The prefix is chosen at install time, so the .pc file and the CMake files
# are relative to where they are installed.
include(GNUInstallDirs)

# The shared library is made of the static libraries' own objects (no
# second compile), so those are position-independent; without semantic
# interposition GCC still inlines and calls directly inside the library,
# as it did before they were PIC.
set(SC_PACKAGED_LIBS shearcast shearcast_server shearcast_client)
set_target_properties(${SC_PACKAGED_LIBS} PROPERTIES POSITION_INDEPENDENT_CODE ON)
foreach(t ${SC_PACKAGED_LIBS})
  target_compile_options(${t} PRIVATE -fno-semantic-interposition)
endforeach()

# Exactly the public headers' declarations are exported: a version script
# generated from include/shearcast/*.h at build time (cmake/exports.cmake),
# everything else local.
file(GLOB SC_PUBLIC_HEADERS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/include/shearcast/*.h)
set(SC_EXPORT_MAP ${CMAKE_CURRENT_BINARY_DIR}/shearcast.map)
add_custom_command(OUTPUT ${SC_EXPORT_MAP}
  COMMAND ${CMAKE_COMMAND} -DCC=${CMAKE_C_COMPILER} -DINCLUDE=${PROJECT_SOURCE_DIR}/include
          -DOUT=${SC_EXPORT_MAP} -P ${PROJECT_SOURCE_DIR}/cmake/exports.cmake
  DEPENDS ${SC_PUBLIC_HEADERS} ${PROJECT_SOURCE_DIR}/cmake/exports.cmake
  COMMENT "Export list of libshearcast.so from the public headers")
add_custom_target(shearcast_exports DEPENDS ${SC_EXPORT_MAP})

add_library(shearcast_shared SHARED)
target_sources(shearcast_shared PRIVATE $<TARGET_OBJECTS:shearcast>
  $<TARGET_OBJECTS:shearcast_server> $<TARGET_OBJECTS:shearcast_client>)
# The static libraries' dependencies (libpng, niftilib, teem, libjpeg-turbo,
# jansson, libwebsockets, MPI, ...): private, they are not in the
# interface of shearcast::shearcast.
target_link_libraries(shearcast_shared PRIVATE ${SC_PACKAGED_LIBS})
target_include_directories(shearcast_shared INTERFACE
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
add_dependencies(shearcast_shared shearcast_exports)
target_link_options(shearcast_shared PRIVATE -Wl,--version-script=${SC_EXPORT_MAP})
# Every symbol resolved at link time, but in the libFuzzer build, whose
# objects call into runtimes that only the fuzz executables link.
if(NOT SC_FUZZ)
  target_link_options(shearcast_shared PRIVATE -Wl,--no-undefined)
endif()
set_target_properties(shearcast_shared PROPERTIES
  OUTPUT_NAME shearcast EXPORT_NAME shearcast
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}
  LINK_DEPENDS ${SC_EXPORT_MAP})

# The libraries a static link needs after libshearcast.a, as link names
# (-lNAME, found where the linker looks) for those in the system's library
# folders, full paths for the others (MPI's): CMake's find results and
# pkg-config's, which differ from machine to machine, never exported as
# targets.  SC_STATIC_DEPS for the CMake package, SC_PC_LIBS_PRIVATE
# below for pkg-config.
set(SC_STATIC_DEPS "")
foreach(lib ${PNG_LIBRARIES} ${ZLIB_LIBRARIES} ${BZIP2_LIBRARIES} ${NIFTI2_LIBRARY}
            ${ZNZ_LIBRARY} ${TEEM_LIBRARY} ${JANSSON_LINK_LIBRARIES}
            ${TURBOJPEG_LINK_LIBRARIES} ${WEBP_LINK_LIBRARIES} ${LWS_LINK_LIBRARIES}
            ${GDCM_LIBRARIES} ${MPI_C_LIBRARIES})
  get_filename_component(dir ${lib} DIRECTORY)
  get_filename_component(name ${lib} NAME_WE)
  string(REGEX REPLACE "^lib" "" name ${name})
  if(dir MATCHES "^/usr/lib(/${CMAKE_LIBRARY_ARCHITECTURE})?$")
    list(APPEND SC_STATIC_DEPS ${name})
  else()
    list(APPEND SC_STATIC_DEPS ${lib})
  endif()
endforeach()
list(REMOVE_DUPLICATES SC_STATIC_DEPS)
list(APPEND SC_STATIC_DEPS stdc++ m -pthread)   # GDCM is C++ (src/io/dicom.cpp)

# libshearcast.a: the objects of the shared library in one archive (its
# own folder: the build's internal libshearcast.a has the name already).
# Every symbol is there, not only the public ones, as in any archive.
add_library(shearcast_static STATIC $<TARGET_OBJECTS:shearcast>
  $<TARGET_OBJECTS:shearcast_server> $<TARGET_OBJECTS:shearcast_client>)
set_target_properties(shearcast_static PROPERTIES OUTPUT_NAME shearcast
  EXPORT_NAME shearcast_static ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/static)
target_include_directories(shearcast_static INTERFACE
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(shearcast_static INTERFACE ${SC_STATIC_DEPS})

install(TARGETS shearcast_shared shearcast_static EXPORT shearcastTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/include/shearcast
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} FILES_MATCHING PATTERN "*.h")
install(TARGETS shearcast-cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/web/
  DESTINATION ${CMAKE_INSTALL_DATADIR}/shearcast/web)

# find_package(shearcast): shearcast::shearcast, relocatable.
include(CMakePackageConfigHelpers)
set(SC_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/shearcast)
install(EXPORT shearcastTargets NAMESPACE shearcast:: DESTINATION ${SC_CMAKE_DIR})
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/shearcastConfig.cmake
  "include(\"\${CMAKE_CURRENT_LIST_DIR}/shearcastTargets.cmake\")\n")
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/shearcastConfigVersion.cmake
  COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/shearcastConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/shearcastConfigVersion.cmake DESTINATION ${SC_CMAKE_DIR})

# pkg-config: the prefix relative to the .pc file (${pcfiledir}); the
# dependencies private (only a static link needs them): those with .pc
# files in Requires.private (cmake/shearcast.pc.in), the others in
# Libs.private: bzip2, niftilib, teem and GDCM have none on Debian, MPI's
# depends on the MPI chosen (CMake found the libraries), and GDCM needs the
# C++ library.
set(SC_PC_DIR ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
file(RELATIVE_PATH SC_PC_PREFIX /${SC_PC_DIR} /)
string(REGEX REPLACE "/$" "" SC_PC_PREFIX "${SC_PC_PREFIX}")
set(SC_PC_LIBS_PRIVATE "")
foreach(lib ${NIFTI2_LIBRARY} ${ZNZ_LIBRARY} ${TEEM_LIBRARY} ${BZIP2_LIBRARIES}
            ${GDCM_LIBRARIES} ${MPI_C_LIBRARIES})
  get_filename_component(dir ${lib} DIRECTORY)
  get_filename_component(name ${lib} NAME_WE)
  string(REGEX REPLACE "^lib" "" name ${name})
  if(NOT dir MATCHES "^/usr/lib(/${CMAKE_LIBRARY_ARCHITECTURE})?$")
    string(APPEND SC_PC_LIBS_PRIVATE " -L${dir}")
  endif()
  string(APPEND SC_PC_LIBS_PRIVATE " -l${name}")
endforeach()
string(APPEND SC_PC_LIBS_PRIVATE " -lstdc++ -lm -pthread")
configure_file(${PROJECT_SOURCE_DIR}/cmake/shearcast.pc.in
  ${CMAKE_CURRENT_BINARY_DIR}/shearcast.pc @ONLY)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/shearcast.pc DESTINATION ${SC_PC_DIR})

# The installed `shearcast serve` serves the installed web client: its
# folder relative to the executable's (cli/serve.c, /proc/self/exe).
file(RELATIVE_PATH SC_WEB_REL /${CMAKE_INSTALL_BINDIR} /${CMAKE_INSTALL_DATADIR}/shearcast/web)
target_compile_definitions(shearcast-cli PRIVATE SC_INSTALLED_WEB="${SC_WEB_REL}")

# shearcast(1), from every command's --help (cli/man.c).
set(SC_MAN_PAGE ${CMAKE_CURRENT_BINARY_DIR}/shearcast.1)
add_custom_command(OUTPUT ${SC_MAN_PAGE}
  COMMAND $<TARGET_FILE:shearcast-cli> man > ${SC_MAN_PAGE}.tmp
  COMMAND ${CMAKE_COMMAND} -E rename ${SC_MAN_PAGE}.tmp ${SC_MAN_PAGE}
  DEPENDS shearcast-cli
  COMMENT "shearcast(1) from the option tables")
add_custom_target(shearcast_man ALL DEPENDS ${SC_MAN_PAGE})
install(FILES ${SC_MAN_PAGE} DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)
