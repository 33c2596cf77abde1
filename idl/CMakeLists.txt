# Wire types. idlc_generate makes an INTERFACE library whose sources are the
# generated .c files (every consumer would compile them again), so they are
# compiled exactly once here, as C (they use C99 compound literals).
idlc_generate(TARGET armada_idl_gen FILES armada.idl)

get_target_property(_armada_idl_sources armada_idl_gen INTERFACE_SOURCES)
get_target_property(_armada_idl_include armada_idl_gen INTERFACE_INCLUDE_DIRECTORIES)

# The XCDR1 variant (scenario key dds.representation: xcdr1, for Fast DDS peers): the same C
# structs, descriptors armada_<T>_xcdr1_desc from armada.idl with @appendable turned @final
# (cmake/armada_xcdr1.cmake); the build fails if its C header is not armada.h.
include(${PROJECT_SOURCE_DIR}/cmake/armada_xcdr1.cmake)
armada_xcdr1_generate(OUT_DIR ${CMAKE_CURRENT_BINARY_DIR}/xcdr1 IDL ${CMAKE_CURRENT_SOURCE_DIR}/armada.idl
                      CHECK_HEADER ${CMAKE_CURRENT_BINARY_DIR}/armada.h)

add_library(armada_idl STATIC ${_armada_idl_sources} ${ARMADA_XCDR1_SOURCES})
add_dependencies(armada_idl armada_idl_gen)
set_target_properties(armada_idl PROPERTIES
  LINKER_LANGUAGE C
  C_STANDARD 99
  C_STANDARD_REQUIRED ON)
target_include_directories(armada_idl PUBLIC ${_armada_idl_include} ${CMAKE_CURRENT_BINARY_DIR}/xcdr1)
target_link_libraries(armada_idl PUBLIC CycloneDDS::ddsc)

# The IDL text itself, for recordings (MCAP `omgidl` schemas carry it verbatim).
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS armada.idl)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/armada.idl ARMADA_IDL_TEXT)
# As C string literals, one per line: escape backslashes and quotes, end lines with \n.
string(REPLACE "\\" "\\\\" _t "${ARMADA_IDL_TEXT}")
string(REPLACE "\"" "\\\"" _t "${_t}")
string(REPLACE "\n" "\\n\"\n\"" _t "${_t}")
set(ARMADA_IDL_C_LITERAL "\"${_t}\"")
configure_file(idl_text.c.in ${CMAKE_CURRENT_BINARY_DIR}/armada_idl_text.c @ONLY)
add_library(armada_idl_text STATIC ${CMAKE_CURRENT_BINARY_DIR}/armada_idl_text.c)
set_target_properties(armada_idl_text PROPERTIES C_STANDARD 99)
target_include_directories(armada_idl_text PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
